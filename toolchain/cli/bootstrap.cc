// `trajcast bootstrap`: detector at the first frame of each window, MIL tracking to its end, the
// KL failure test, optional review sheets and scoring against a synthetic scene's truth.
// Flags only; the run is bootstrap::RunBootstrapCommand (toolchain/bootstrap/command.h).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "toolchain/bootstrap/command.h"
#include "toolchain/cli/commands.h"
#include "toolchain/report/review_page.h"

namespace trajcast::cli {
namespace {

struct BootstrapCliOptions {
  bootstrap::BootstrapCommand command;
  std::string classes = "car,bus,truck", min_box = "20x15", frames, failure_checks = "kl,fb,static";
  bool quiet = false, no_prefetch = false, probe = false;
};

// "A:B" (A inclusive, B exclusive), "A:" (to the end), ":B" (from 0); non-negative integers.
void ParseFrames(const std::string& s, int64_t* first, int64_t* end) {
  const auto bad = [&] { return CLI::ValidationError("--frames", "--frames '" + s + "': expected A:B, A: or :B (frame indices, B >= A)"); };
  const size_t colon = s.find(':');
  if (colon == std::string::npos || s.find(':', colon + 1) != std::string::npos) throw bad();
  auto number = [&](const std::string& t, int64_t dflt) -> int64_t {
    if (t.empty()) return dflt;
    if (t.find_first_not_of("0123456789") != std::string::npos || t.size() > 15) throw bad();
    return std::stoll(t);
  };
  *first = number(s.substr(0, colon), 0);
  *end = number(s.substr(colon + 1), -1);
  if (*end >= 0 && *end < *first) throw bad();
}

bootstrap::BoxSize ParseMinBox(const std::string& s) {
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

void Run(BootstrapCliOptions& o) {
  auto& r = o.command.run;
  if (o.probe) return bootstrap::ProbeVideo(r);
  if (o.command.detector.empty()) throw CLI::RequiredError("--detector");
  if (o.command.out.empty()) throw CLI::RequiredError("--out");
  if (!o.frames.empty()) ParseFrames(o.frames, &r.first_frame, &r.end_frame);
  o.command.classes_text = o.classes;
  r.selection.classes = SplitCommas(o.classes);
  r.selection.min_box = ParseMinBox(o.min_box);
  bootstrap::ParseFailureChecks(o.failure_checks, &r.checks);
  r.progress = !o.quiet;
  r.prefetch = !o.no_prefetch;
  bootstrap::RunBootstrapCommand(o.command);
  if (!r.review_dir.empty()) {  // the review page for the human step (toolchain/report/review_page.h)
    const std::string page = (std::filesystem::path(r.review_dir) / "review.html").string();
    const auto st = report::WriteReviewPage(o.command.out, r.review_dir, page);
    if (!o.quiet) std::printf("review page: %zu tracks -> %s\n", st.tracks, page.c_str());
  }
}

// The video, the detector, the outputs and the windows (the help lists the flags in this order).
void AddInputFlags(CLI::App* sub, BootstrapCliOptions* opt) {
  auto& r = opt->command.run;
  sub->add_option("--video", r.video, "Video file, or a directory of frames (.png/.jpg, name order)")->required();
  sub->add_option("--detector", opt->command.detector,
                  "darknet:CFG:WEIGHTS | yolofastestv2:ONNX | tf-faster-rcnn:PB:PBTXT | labels:CSV (required)");
  sub->add_option("--out", opt->command.out, "Output tracks CSV (written atomically; required)");
  sub->add_option("--frames", opt->frames,
                  "A:B, A: or :B: only the windows that START in [A, B) (output frame indices); shards of a "
                  "video give the tracks of one whole run (ids = window x max-vehicles + rank)");
  sub->add_option("--provenance", opt->command.provenance,
                  "Also write this JSON: video, shard, detector, settings, track ids (read by trajcast merge)");
  sub->add_flag("--probe", opt->probe,
                "Print the video's estimated frame count, rate and size as JSON and exit (no --detector/--out)");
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
}

// MIL tracking and its threads.
void AddTrackingFlags(CLI::App* sub, BootstrapCliOptions* opt) {
  auto& r = opt->command.run;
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
}

// The failure checks.
void AddFailureFlags(CLI::App* sub, BootstrapCliOptions* opt) {
  auto& r = opt->command.run;
  sub->add_option("--kl-frames", r.failure.frames, "Failure test: first/last F frames")->capture_default_str();
  sub->add_option("--hist-space", r.failure.space, "Failure test histogram: hsv (H x S) or bgr (B x G x R)")
      ->capture_default_str();
  sub->add_option("--hist-bins", r.failure.bins, "Failure test: bins per channel")->capture_default_str();
  sub->add_option("--kl-epsilon", r.failure.epsilon, "Failure test: smoothing added to every bin")
      ->capture_default_str();
  sub->add_option("--kl-margin", r.failure.margin, "Failure test: failed if KL+ > KL- + margin")
      ->capture_default_str();
  sub->add_option("--failure-checks", opt->failure_checks,
                  "Failure checks, any of kl,redetect,fb,static (a track is flagged if any flags it, or MIL "
                  "lost it; failure_checks.h)")
      ->capture_default_str();
  sub->add_option("--redetect-iou", r.checks.redetect_iou, "redetect: failed if no detection at the window's end has this IoU")
      ->capture_default_str();
  sub->add_option("--fb-frac", r.checks.fb_frac, "fb: failed if the backward track ends > this x box width off the start")
      ->capture_default_str();
  sub->add_option("--static-frames", r.checks.still_frames, "static: frames over which the box must stop")
      ->capture_default_str();
  sub->add_option("--static-px", r.checks.still_px, "static: stopped = the centre moved at most this (pixels)")
      ->capture_default_str();
  sub->add_option("--static-change", r.checks.still_change, "static: in-box change >= this x the scene's")
      ->capture_default_str();
  sub->add_option("--static-scene", r.checks.still_scene, "static: the scene moves = mean |grey difference| >= this")
      ->capture_default_str();
  sub->add_option("--edge-px", r.checks.edge_px, "static: a stopped box this close to the left/right edge fails")
      ->capture_default_str();
}

// Review sheets and scoring against a synthetic scene's truth.
void AddReviewFlags(CLI::App* sub, BootstrapCliOptions* opt) {
  auto& r = opt->command.run;
  sub->add_option("--review", r.review_dir, "Write contact sheets and window strips (JPEG) and review.html to this directory");
  sub->add_option("--truth", opt->command.truth, "Score against a synthetic scene's truth.csv");
  sub->add_option("--scene", opt->command.scene, "scene.json of the synthetic scene (default: beside --truth)");
  sub->add_option("--scores", opt->command.scores, "Scores JSON (default: OUT with extension .scores.json)");
  sub->add_option("--match-iou", opt->command.score.match_iou, "Scoring: IoU to match a track to truth")
      ->capture_default_str();
  sub->add_option("--truth-fail-frac", opt->command.score.fail_frac,
                  "Scoring: a track truly failed if its end centre error > this x truth width")
      ->capture_default_str();
  sub->add_option("--sequence", r.sequence, "The tracks CSV sequence name (default: the video's file stem)");
  sub->add_flag("--quiet", opt->quiet, "No progress bar (warnings are still printed)");
}

}  // namespace

void SetupBootstrapCommand(CLI::App& app) {
  auto opt = std::make_shared<BootstrapCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "bootstrap",
      "Trajectories from dashcam video: detect at each window's first frame (t = k(beta+1)), MIL-track to its "
      "end, flag tracking failures by the KL histogram test");
  AddInputFlags(sub, opt.get());
  AddTrackingFlags(sub, opt.get());
  AddFailureFlags(sub, opt.get());
  AddReviewFlags(sub, opt.get());
  sub->callback([opt] { Run(*opt); });
}

}  // namespace trajcast::cli
