#include "toolchain/bootstrap/command.h"

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>
#include <stdexcept>

#include "formats/atomic_file.h"
#include "formats/tracks_csv.h"
#include "host/version.h"
#include "toolchain/bootstrap/bootstrap.h"
#include "toolchain/bootstrap/detector.h"
#include "toolchain/bootstrap/frame_source.h"
#include "toolchain/bootstrap/scoring.h"

namespace trajcast::bootstrap {
namespace {

void RequireWritableParent(const std::string& path, const std::string& flag) {
  namespace fs = std::filesystem;
  fs::path parent = fs::path(path).parent_path();
  if (parent.empty()) parent = ".";
  std::error_code ec;
  if (!fs::is_directory(parent, ec)) {
    throw std::runtime_error(flag + " '" + path + "': directory '" + parent.string() + "' does not exist");
  }
  if (access(parent.c_str(), W_OK) != 0) {
    throw std::runtime_error(flag + " '" + path + "': directory '" + parent.string() + "' is not writable");
  }
  if (fs::is_directory(path, ec)) throw std::runtime_error(flag + " '" + path + "' is a directory");
}

// Where these tracks came from (read by `trajcast merge`, toolchain/bootstrap/merge.h).
void WriteProvenance(const BootstrapCommand& o, const BootstrapResult& res) {
  const BootstrapOptions& r = o.run;
  int64_t id_min = -1, id_max = -1;
  for (const auto& t : res.tracks) {
    id_min = id_min < 0 ? t.track_id : std::min(id_min, t.track_id);
    id_max = std::max(id_max, t.track_id);
  }
  nlohmann::json p = {{"tool", std::string("trajcast ") + kToolVersion},
                      {"tracks", o.out},
                      {"video", r.video},
                      {"sequence", res.sequence},
                      {"detector", o.detector},
                      {"frames", {{"first", r.first_frame}, {"end", r.end_frame < 0 ? nlohmann::json() : nlohmann::json(r.end_frame)}}},
                      {"frames_read", res.frames},
                      {"fps", res.fps},
                      {"source_fps", res.source_fps},
                      {"alpha", r.alpha},
                      {"beta", r.beta},
                      {"max_vehicles", r.selection.max_vehicles},
                      {"classes", o.classes_text},
                      {"conf", r.selection.conf},
                      {"windows", res.windows},
                      {"windows_without_vehicles", res.windows_without_vehicles},
                      {"track_count", res.tracks.size()},
                      {"track_ids", id_min < 0 ? nlohmann::json() : nlohmann::json({id_min, id_max})},
                      {"seconds", res.seconds_total},
                      {"warnings", res.warnings}};
  formats::WriteFileAtomically(o.provenance, p.dump(2) + "\n");
}

double EndToEndFps(const BootstrapResult& res) {
  return res.seconds_total > 0 ? static_cast<double>(res.frames) / res.seconds_total : 0;
}

void PrintSummary(const BootstrapCommand& o, const BootstrapResult& res) {
  const BootstrapOptions& r = o.run;
  int full = 0, flagged = 0;
  for (const auto& t : res.tracks) {
    full += static_cast<int>(t.boxes.size()) >= r.beta ? 1 : 0;
    flagged += t.flagged ? 1 : 0;
  }
  const double fps = EndToEndFps(res);
  std::printf("%s: %lld frames at %.3g fps (%dx%d), %d windows (%d without vehicles), %zu tracks, "
              "%d with >= %d steps, %d flagged as failures (checks %s; MIL lost %d) -> %s\n",
              res.sequence.c_str(), static_cast<long long>(res.frames), res.fps, res.frame_size.width,
              res.frame_size.height, res.windows, res.windows_without_vehicles, res.tracks.size(), full, r.beta,
              flagged, FailureChecksText(r.checks).c_str(),
              static_cast<int>(std::count_if(res.tracks.begin(), res.tracks.end(), [](const BootTrack& t) { return t.lost; })),
              o.out.c_str());
  // Which check flagged how many tracks: on a real clip (no truth) this is what a reviewer checks first.
  std::string by_check;
  for (int c = 0; c < kNumChecks; ++c) {
    int judged = 0, failed = 0;
    for (const auto& t : res.tracks) {
      judged += t.checks[static_cast<size_t>(c)].judged ? 1 : 0;
      failed += t.checks[static_cast<size_t>(c)].judged && t.checks[static_cast<size_t>(c)].failed ? 1 : 0;
    }
    if (judged > 0) by_check += std::string(by_check.empty() ? "" : ", ") + CheckName(c) + " " + std::to_string(failed);
  }
  if (!by_check.empty()) std::printf("flagged by each check (of the tracks MIL did not lose): %s\n", by_check.c_str());
  std::printf("tracking: MIL on the frame scaled by %.3g, search radius %d px, %d features\n", res.mil.track_scale,
              res.mil.search_radius, res.mil.num_features);
  std::printf("throughput: %.1f fps end to end (%.2fx real time at 20 fps); seconds: decode wait %.2f, detect %.2f, "
              "track %.2f, failure checks %.2f (fb %.2f), review %.2f, total %.2f\n",
              fps, fps / 20.0, res.seconds_decode, res.seconds_detect, res.seconds_track, res.seconds_failure_test,
              res.seconds_fb, res.seconds_review, res.seconds_total);
}

// The tracks against the scene's truth: the scores file and their summary.
void ScoreTracks(const BootstrapCommand& o, const BootstrapResult& res, const formats::TracksFile& truth,
                 const std::set<int64_t>& opposite) {
  const BootstrapOptions& r = o.run;
  const double fps = EndToEndFps(res);
  const Scores s = ScoreAgainstTruth(res, truth, opposite, o.score);
  nlohmann::json j = ScoresToJson(s, o.score);
  j["sequence"] = res.sequence;
  j["truth"] = o.truth;
  j["scene"] = o.scene;
  j["settings"] = {{"track_scale", res.mil.track_scale}, {"mil_search", res.mil.search_radius},
                   {"mil_features", res.mil.num_features}, {"mil_pos_radius", res.mil.init_radius},
                   {"mil_negatives", res.mil.max_negatives}, {"hist_space", r.failure.space},
                   {"hist_bins", r.failure.bins}, {"kl_frames", r.failure.frames},
                   {"kl_margin", r.failure.margin}, {"failure_checks", FailureChecksText(r.checks)},
                   {"redetect_iou", r.checks.redetect_iou}, {"fb_frac", r.checks.fb_frac},
                   {"static_frames", r.checks.still_frames}, {"static_px", r.checks.still_px},
                   {"static_change", r.checks.still_change}, {"static_scene", r.checks.still_scene},
                   {"edge_px", r.checks.edge_px}};
  j["seconds"] = {{"total", res.seconds_total}, {"track", res.seconds_track}, {"detect", res.seconds_detect},
                  {"failure_test", res.seconds_failure_test}, {"fb", res.seconds_fb}};
  j["fps"] = fps;
  formats::WriteFileAtomically(o.scores, j.dump(2) + "\n");
  auto pr = [](const CheckScore& c) {
    char b[160];
    std::snprintf(b, sizeof b, "tp %d fp %d fn %d tn %d, precision %s, recall %s", c.tp, c.fp, c.fn, c.tn,
                  c.precision_defined ? std::to_string(c.precision).substr(0, 5).c_str() : "n/a",
                  c.recall_defined ? std::to_string(c.recall).substr(0, 5).c_str() : "n/a");
    return std::string(b);
  };
  // The headline is what the CSV's flags did (the selected checks combined); the KL test alone,
  // the paper's, is the first "check" line below.
  std::printf("truth: %d of %zu tracks matched, mean centre error %.2f px over %lld observations (median track "
              "%.2f px); flags (%s): %s -> %s\n",
              s.matched, s.tracks.size(), s.mean_centre_error_px, static_cast<long long>(s.observations),
              s.median_track_error_px, FailureChecksText(r.checks).c_str(), pr(s.combined).c_str(), o.scores.c_str());
  for (int c = 0; c < kNumChecks; ++c) {
    if (s.ran[static_cast<size_t>(c)]) std::printf("  check %-8s %s\n", CheckName(c), pr(s.checks[static_cast<size_t>(c)]).c_str());
  }
  std::printf("  combined (%s) %s; MIL lost %d track(s), judged by no check\n", FailureChecksText(r.checks).c_str(),
              pr(s.combined).c_str(), s.lost);
}

}  // namespace

void RunBootstrapCommand(BootstrapCommand o) {
  auto& r = o.run;
  CheckOptions(r);
  // Everything that can be checked without reading a frame comes first: the output paths, the
  // video's existence, the truth files, then the detector (which loads and probes its model).
  RequireWritableParent(o.out, "--out");
  if (!std::filesystem::exists(r.video)) throw std::runtime_error("video '" + r.video + "' does not exist");
  if (!r.review_dir.empty()) formats::EnsureDirectory(r.review_dir);
  formats::TracksFile truth;
  std::set<int64_t> opposite;
  if (!o.truth.empty()) {
    truth = formats::ReadTracksCsv(o.truth);
    if (o.scene.empty()) {
      const auto beside = std::filesystem::path(o.truth).parent_path() / "scene.json";
      if (std::filesystem::exists(beside)) o.scene = beside.string();
    }
    if (!o.scene.empty()) opposite = ReadOppositeTrackIds(o.scene);
    if (o.scores.empty()) o.scores = std::filesystem::path(o.out).replace_extension(".scores.json").string();
    RequireWritableParent(o.scores, "--scores");
  }
  if (!o.provenance.empty()) RequireWritableParent(o.provenance, "--provenance");
  const std::unique_ptr<Detector> detector =
      MakeDetector(ParseDetectorSpec(o.detector), std::min(0.2f, r.selection.conf));

  const BootstrapResult res = RunBootstrap(r, *detector);
  const formats::TracksFile file = ToTracksFile(res);
  formats::WriteTracksCsv(o.out, file);
  if (!o.provenance.empty()) WriteProvenance(o, res);
  PrintSummary(o, res);
  if (!o.truth.empty()) ScoreTracks(o, res, truth, opposite);
}

void ProbeVideo(const BootstrapOptions& o) {
  if (!std::filesystem::exists(o.video)) throw std::runtime_error("video '" + o.video + "' does not exist");
  const FrameSource src(o.video, o.fps, o.dir_fps);
  const nlohmann::json j = {{"video", o.video},
                            {"sequence", o.sequence.empty() ? src.stem() : o.sequence},
                            {"frames_estimated", src.estimated_frames()},
                            {"fps", src.fps()},
                            {"source_fps", src.source_fps()},
                            {"width", src.frame_size().width},
                            {"height", src.frame_size().height}};
  std::printf("%s\n", j.dump(2).c_str());
}

}  // namespace trajcast::bootstrap
