// `trajcast bootstrap`: detector at the first frame of each window, MIL tracking to its end, the
// KL failure test, optional review sheets and scoring against a synthetic scene's truth.
// See toolchain/bootstrap/bootstrap.h for the windows and toolchain/bootstrap/failure_test.h for
// the test.
#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "formats/atomic_file.h"
#include "formats/tracks_csv.h"
#include "toolchain/bootstrap/bootstrap.h"
#include "toolchain/bootstrap/detector.h"
#include "toolchain/bootstrap/scoring.h"
#include "toolchain/cli/commands.h"
#include "toolchain/report/review_page.h"

namespace trajcast::cli {
namespace {

struct BootstrapCliOptions {
  bootstrap::BootstrapOptions run;
  std::string detector, out, classes = "car,bus,truck", min_box = "20x15";
  std::string truth, scene, scores;
  bootstrap::ScoreParams score;
  bool quiet = false, no_prefetch = false;
};

cv::Size ParseMinBox(const std::string& s) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') || w < 1 || h < 1) {
    throw std::runtime_error("--min-box '" + s + "': expected WxH, e.g. 20x15");
  }
  return {w, h};
}

std::vector<std::string> SplitCommas(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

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

void Run(BootstrapCliOptions& o) {
  auto& r = o.run;
  r.selection.classes = SplitCommas(o.classes);
  r.selection.min_box = ParseMinBox(o.min_box);
  r.progress = !o.quiet;
  r.prefetch = !o.no_prefetch;
  bootstrap::CheckOptions(r);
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
    if (!o.scene.empty()) opposite = bootstrap::ReadOppositeTrackIds(o.scene);
    if (o.scores.empty()) o.scores = std::filesystem::path(o.out).replace_extension(".scores.json").string();
    RequireWritableParent(o.scores, "--scores");
  }
  const std::unique_ptr<bootstrap::Detector> detector =
      bootstrap::MakeDetector(bootstrap::ParseDetectorSpec(o.detector), std::min(0.2f, r.selection.conf));

  const bootstrap::BootstrapResult res = bootstrap::RunBootstrap(r, *detector);
  const formats::TracksFile file = bootstrap::ToTracksFile(res);
  formats::WriteTracksCsv(o.out, file);
  if (!r.review_dir.empty()) {  // the review page for the human step (toolchain/report/review_page.h)
    const auto page = report::WriteReviewPage(o.out, r.review_dir, (std::filesystem::path(r.review_dir) / "review.html").string());
    if (!o.quiet) std::printf("review page: %zu tracks -> %s/review.html\n", page.tracks, r.review_dir.c_str());
  }

  int full = 0, flagged = 0;
  for (const auto& t : res.tracks) {
    full += static_cast<int>(t.boxes.size()) >= r.beta ? 1 : 0;
    flagged += t.verdict.failed ? 1 : 0;
  }
  const double fps = res.seconds_total > 0 ? static_cast<double>(res.frames) / res.seconds_total : 0;
  std::printf("%s: %lld frames at %.3g fps (%dx%d), %d windows (%d without vehicles), %zu tracks, "
              "%d with >= %d steps, %d flagged as failures -> %s\n",
              res.sequence.c_str(), static_cast<long long>(res.frames), res.fps, res.frame_size.width,
              res.frame_size.height, res.windows, res.windows_without_vehicles, res.tracks.size(), full, r.beta,
              flagged, o.out.c_str());
  std::printf("tracking: MIL on the frame scaled by %.3g, search radius %d px, %d features\n", res.mil.track_scale,
              res.mil.search_radius, res.mil.num_features);
  std::printf("throughput: %.1f fps end to end (%.2fx real time at 20 fps); seconds: decode wait %.2f, detect %.2f, "
              "track %.2f, failure test %.2f, review %.2f, total %.2f\n",
              fps, fps / 20.0, res.seconds_decode, res.seconds_detect, res.seconds_track, res.seconds_failure_test,
              res.seconds_review, res.seconds_total);
  if (!o.truth.empty()) {
    const bootstrap::Scores s = bootstrap::ScoreAgainstTruth(res, truth, opposite, o.score);
    nlohmann::json j = bootstrap::ScoresToJson(s, o.score);
    j["sequence"] = res.sequence;
    j["truth"] = o.truth;
    j["scene"] = o.scene;
    j["settings"] = {{"track_scale", res.mil.track_scale}, {"mil_search", res.mil.search_radius},
                     {"mil_features", res.mil.num_features}, {"mil_pos_radius", res.mil.init_radius},
                     {"mil_negatives", res.mil.max_negatives}, {"hist_space", r.failure.space},
                     {"hist_bins", r.failure.bins}, {"kl_frames", r.failure.frames},
                     {"kl_margin", r.failure.margin}};
    j["fps"] = fps;
    formats::WriteFileAtomically(o.scores, j.dump(2) + "\n");
    std::printf("truth: %d of %zu tracks matched, mean centre error %.2f px over %lld observations (median track "
                "%.2f px); failure test: tp %d fp %d fn %d tn %d, precision %s, recall %s -> %s\n",
                s.matched, s.tracks.size(), s.mean_centre_error_px, static_cast<long long>(s.observations),
                s.median_track_error_px, s.tp, s.fp, s.fn, s.tn,
                s.precision_defined ? std::to_string(s.precision).c_str() : "n/a",
                s.recall_defined ? std::to_string(s.recall).c_str() : "n/a", o.scores.c_str());
  }
}

}  // namespace

void SetupBootstrapCommand(CLI::App& app) {
  auto opt = std::make_shared<BootstrapCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "bootstrap",
      "Trajectories from dashcam video: detect at each window's first frame (t = k(beta+1)), MIL-track to its "
      "end, flag tracking failures by the KL histogram test");
  auto& r = opt->run;
  sub->add_option("--video", r.video, "Video file, or a directory of frames (.png/.jpg, name order)")->required();
  sub->add_option("--detector", opt->detector,
                  "darknet:CFG:WEIGHTS | yolofastestv2:ONNX | tf-faster-rcnn:PB:PBTXT | labels:CSV")
      ->required();
  sub->add_option("--out", opt->out, "Output tracks CSV (written atomically)")->required();
  sub->add_option("--alpha", r.alpha, "Forecaster input length (checked: alpha < beta)")->capture_default_str();
  sub->add_option("--beta", r.beta, "Window length: a track has beta+1 observations")->capture_default_str();
  sub->add_option("--max-vehicles", r.selection.max_vehicles, "Vehicles tracked per window (largest boxes first)")
      ->capture_default_str();
  sub->add_option("--classes", opt->classes, "COCO classes to track")->capture_default_str();
  sub->add_option("--conf", r.selection.conf, "Minimum detection score")->capture_default_str();
  sub->add_option("--min-box", opt->min_box, "Minimum box WxH in pixels")->capture_default_str();
  sub->add_option("--fps", r.fps,
                  "Resample the source to this rate (nearest frame time); output frame indices are in this rate")
      ->check(CLI::PositiveNumber);
  sub->add_option("--dir-fps", r.dir_fps, "Frame rate of a directory of frames")->capture_default_str();
  sub->add_option("--track-scale", r.mil.track_scale,
                  "MIL runs on the frame scaled by this; 0: automatic, at most --track-width pixels wide")
      ->capture_default_str();
  sub->add_option("--track-width", r.mil.track_width, "Width of the tracking frame when --track-scale is 0")
      ->capture_default_str();
  sub->add_option("--mil-search", r.mil.search_radius,
                  "MIL search radius in tracking-frame pixels; 0: automatic, round(25 x scale)")
      ->capture_default_str();
  sub->add_option("--mil-features", r.mil.num_features, "MIL Haar features (>= 250 in OpenCV 4.6)")
      ->capture_default_str();
  sub->add_option("--mil-pos-radius", r.mil.init_radius, "MIL positives radius (samplerInitInRadius)")
      ->capture_default_str();
  sub->add_option("--mil-negatives", r.mil.max_negatives, "MIL negatives per update (samplerInitMaxNegNum)")
      ->capture_default_str();
  sub->add_option("--threads", r.threads, "OpenCV threads (MIL feature extraction, detector); trackers run serially, see bootstrap.h")->capture_default_str();
  sub->add_flag("--no-prefetch", opt->no_prefetch, "Decode in the pipeline's thread (no read-ahead)");
  sub->add_option("--kl-frames", r.failure.frames, "Failure test: first/last F frames")->capture_default_str();
  sub->add_option("--hist-space", r.failure.space, "Failure test histogram: hsv (H x S) or bgr (B x G x R)")
      ->capture_default_str();
  sub->add_option("--hist-bins", r.failure.bins, "Failure test: bins per channel")->capture_default_str();
  sub->add_option("--kl-epsilon", r.failure.epsilon, "Failure test: smoothing added to every bin")
      ->capture_default_str();
  sub->add_option("--kl-margin", r.failure.margin, "Failure test: failed if KL+ > KL- + margin")
      ->capture_default_str();
  sub->add_option("--review", r.review_dir, "Write contact sheets and window strips (PNG) to this directory");
  sub->add_option("--truth", opt->truth, "Score against a synthetic scene's truth.csv");
  sub->add_option("--scene", opt->scene, "scene.json of the synthetic scene (default: beside --truth)");
  sub->add_option("--scores", opt->scores, "Scores JSON (default: OUT with extension .scores.json)");
  sub->add_option("--match-iou", opt->score.match_iou, "Scoring: IoU to match a track to truth")
      ->capture_default_str();
  sub->add_option("--truth-fail-frac", opt->score.fail_frac,
                  "Scoring: a track truly failed if its end centre error > this x truth width")
      ->capture_default_str();
  sub->add_option("--sequence", r.sequence, "The tracks CSV sequence name (default: the video's file stem)");
  sub->add_flag("--quiet", opt->quiet, "No progress bar (warnings are still printed)");
  sub->callback([opt] { Run(*opt); });
}

}  // namespace trajcast::cli
