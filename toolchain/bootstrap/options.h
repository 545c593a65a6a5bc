// The settings of `trajcast bootstrap`, free of OpenCV types so that the CLI (and anything else
// that only configures a run) does not see OpenCV. What each setting does is in bootstrap.h,
// failure_test.h and scoring.h.
#ifndef TRAJCAST_TOOLCHAIN_BOOTSTRAP_OPTIONS_H_
#define TRAJCAST_TOOLCHAIN_BOOTSTRAP_OPTIONS_H_

#include <cstdint>
#include <string>
#include <vector>

namespace trajcast::bootstrap {

struct BoxSize {
  int width = 0, height = 0;
};

// Which detections become tracks (SelectVehicles in bootstrap.h).
struct SelectionParams {
  std::vector<std::string> classes = {"car", "bus", "truck"};
  float conf = 0.4f;
  BoxSize min_box = {20, 15};  // pixels
  int max_vehicles = 3;
  float nms_iou = 0.45f;       // across classes: one vehicle seen as "car" and "truck" is one
};

// Defaults chosen on `trajcast synth` scenes (1280x720, 20 fps; README.md): full resolution, a
// search radius of 8 px instead of OpenCV's 25, positives within 2 px instead of 3 and 30 instead
// of 65 negatives per update: the mean centre error did not grow (it fell), the CPU time per
// update fell to about a third.
struct MilParams {
  // Tracking frame = full frame scaled by track_scale (0 < s <= 1); 0: automatic, the scale that
  // makes the tracking frame at most track_width pixels wide (1280x720 -> 0.5 with 640).
  double track_scale = 1;
  int track_width = 640;
  // samplerSearchWinSize in tracking-frame pixels; 0: automatic, OpenCV's default 25 scaled with
  // the frame (round(25 s)).
  int search_radius = 8;
  int init_radius = 2;       // samplerInitInRadius: positives within this radius (also on update)
  int max_negatives = 30;    // samplerInitMaxNegNum: negatives drawn per init and update
  int num_features = 250;    // featureSetNumFeatures (>= 250 in OpenCV 4.6, see CheckOptions)
};

// The tracking-failure test (failure_test.h).
struct FailureTestParams {
  int frames = 5;           // F: first and last frames used
  std::string space = "hsv";  // "hsv" or "bgr"
  int bins = 16;            // per channel (16 beat 8 on the synthetic scenes, README.md)
  double epsilon = 1e-4;    // added to every bin of a normalised histogram before renormalising
  double margin = 0.0;      // failed if kl_positive > kl_negative + margin
};

// The checks beside the paper's KL test (failure_checks.h). A track is flagged when any selected
// check flags it, or when MIL reports it lost.
struct FailureChecksParams {
  // Default kl,fb,static: on the synthetic scenes (README.md, "Failure checks") kl+fb had the best F1
  // (precision 1.00, recall 0.80 against 0.60 for kl alone) and static adds no false alarm there
  // while it catches the box stuck at the image edge on dashcam_freeway; redetect costs precision.
  bool kl = true, redetect = false, fb = true, still = true;  // --failure-checks kl,redetect,fb,static
  double redetect_iou = 0.3;   // redetect: failed if no detector box at the end has IoU >= this
  double fb_frac = 0.5;        // fb: failed if |backward end - start box| centres > this x start width
  int still_frames = 10;       // static: the box's motion is measured over the last K frames
  double still_px = 2.0;       // static: "stopped" = centre moved <= this x (K / 10) pixels, full res
  double still_change = 0.5;   // static: in-box change >= this x the whole frame's change ...
  double still_scene = 4.0;    // ... and the whole frame's mean |grey difference| >= this (scene moves)
  int edge_px = 2;             // static: a stopped box within this of the left/right edge is flagged
};

// "kl,redetect,static" -> the selection in *p (other fields untouched). Throws std::runtime_error
// naming --failure-checks on an unknown or repeated name or an empty list.
void ParseFailureChecks(const std::string& list, FailureChecksParams* p);
std::string FailureChecksText(const FailureChecksParams& p);  // the selection as a comma list
void CheckFailureChecksParams(const FailureChecksParams& p);  // throws naming the flag

struct BootstrapOptions {
  std::string video;          // file or directory of frames
  double fps = 0;             // resample to this rate; 0: keep the source rate
  double dir_fps = 20;        // rate of a frame directory
  int alpha = 25, beta = 50;
  SelectionParams selection;
  MilParams mil;
  FailureTestParams failure;
  FailureChecksParams checks;
  int threads = 2;            // OpenCV threads (cv::setNumThreads) during the run
  bool prefetch = true;       // decode the next frames in a thread of their own
  std::string review_dir;     // empty: no review output
  bool progress = true;       // progress bar on stderr (warnings are printed either way)
  std::string sequence;       // the tracks CSV `sequence`; empty: the video's file stem
  int64_t first_frame = 0;    // process the windows that start in [first_frame, end_frame)
  int64_t end_frame = -1;     // -1: to the end of the video
};

// Scoring against a synthetic scene's truth (scoring.h).
struct ScoreParams {
  double match_iou = 0.3;
  double fail_frac = 0.5;
};

}  // namespace trajcast::bootstrap

#endif  // TRAJCAST_TOOLCHAIN_BOOTSTRAP_OPTIONS_H_
