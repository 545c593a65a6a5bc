// `trajcast bootstrap`: trajectories from raw dashcam video (PAPER.md, "classic bootstrapping").
//
// Windows: window k starts at output frame t_k = k (beta + 1) and covers t_k .. t_k + beta, so
// windows neither overlap nor leave gaps. At t_k the detector runs once; SelectVehicles picks at
// most max_vehicles boxes; each gets a cv::TrackerMIL initialised on that frame and updated on
// every later frame of the window. A track therefore has beta + 1 observations (the detection box
// at t_k, then beta MIL boxes). A window the video ends inside is dropped (warning), so a video
// shorter than beta + 1 frames yields a valid tracks CSV with a header and no rows.
//
// Shards (`--frames A:B`): only the windows whose start t_k is in [A, B) are processed (B < 0: to
// the end); a window that starts inside the range runs to its own end even past B. Track ids are
// k * max_vehicles + j (window k, j-th selected vehicle), so they depend on the window alone: the
// shards of a video, concatenated, give the same tracks (ids, boxes, verdicts) as one run over the
// whole video. Frames before the first window of the range are decoded and skipped (no seeking,
// which is not frame-exact in every container); reading stops at the first window start >= B.
//
// Speed: MIL runs on a grey, `track_scale`-downscaled copy of the frame, with its search radius
// (`mil_search`, in downscaled pixels) and its Haar feature count as parameters. Frames are decoded
// ahead in a thread of their own. The trackers of one frame run one after the other, because
// OpenCV 4.6's MIL is not safe to run in parallel threads (ClfMilBoost::update keeps its scores
// in function-local statics: concurrent updates race and the tracks change from run to run);
// each update spreads its Haar feature extraction over `threads` OpenCV threads instead.
// Boxes are mapped back to full-resolution pixels for output and for the failure test, which
// always uses the full-resolution colour frames (failure_test.h).
#ifndef TRAJCAST_TOOLCHAIN_BOOTSTRAP_BOOTSTRAP_H_
#define TRAJCAST_TOOLCHAIN_BOOTSTRAP_BOOTSTRAP_H_

#include <opencv2/core.hpp>

#include <cstdint>
#include <array>
#include <functional>
#include <string>
#include <vector>

#include "formats/tracks_csv.h"
#include "toolchain/bootstrap/detector.h"
#include "toolchain/bootstrap/failure_checks.h"
#include "toolchain/bootstrap/failure_test.h"
#include "toolchain/bootstrap/options.h"

namespace trajcast::bootstrap {

// Keeps detections of the listed classes with score >= conf and w >= min_box.width and
// h >= min_box.height; suppresses overlaps across classes (IoU > nms_iou, higher score kept); then
// orders by box area (largest first: nearest, best tracked), ties by score, and keeps the first
// max_vehicles.
std::vector<Detection> SelectVehicles(const std::vector<Detection>& dets, const SelectionParams& p);

// Window start frames t_k = k (beta + 1) of the windows that fit completely in n_frames frames.
std::vector<int64_t> WindowStarts(int64_t n_frames, int beta);

// Validates options that need no file; throws std::runtime_error naming the flag.
void CheckOptions(const BootstrapOptions& o);

// The scale and search radius actually used for a frame of the given width (resolves the 0s).
MilParams EffectiveMilParams(const MilParams& p, int frame_width);

struct BootTrack {
  int64_t track_id = 0;  // window * max_vehicles + rank in the window's selection
  int window = 0;        // k of t_k = k (beta + 1), counted from the video's first frame
  int64_t start_frame = 0;
  std::string cls;
  float score = 0;
  FailureVerdict verdict;  // the KL test's own verdict (checks[kCheckKl]); not judged when lost
  bool lost = false;  // MIL reported a loss; the track stops there and is flagged, no check judges it
  std::array<CheckResult, kNumChecks> checks;  // each selected check's verdict (failure_checks.h)
  bool flagged = false;  // any selected check failed, or lost: the tracks CSV's `failed`
  std::vector<cv::Rect2f> boxes;       // one per frame from start_frame, full-resolution pixels
  std::vector<cv::Rect> negatives;     // the failure test's neighbour crops (detection frame)
};

struct BootstrapResult {
  std::string sequence;
  cv::Size frame_size;
  double fps = 0;                   // rate of the frame indices below
  double source_fps = 0;
  std::vector<BootTrack> tracks;
  std::vector<int64_t> source_index;  // output frame -> source frame
  int windows = 0, windows_without_vehicles = 0;  // of the processed range
  int64_t frames = 0;               // output frames read
  int64_t dropped_tail_frames = 0;  // frames of an incomplete last window
  std::vector<std::string> warnings;
  MilParams mil;                    // effective tracking parameters
  // Wall-clock seconds; decode counts only the time the pipeline waited for a frame.
  double seconds_total = 0, seconds_decode = 0, seconds_detect = 0, seconds_track = 0,
         seconds_failure_test = 0, seconds_review = 0;
  double seconds_fb = 0;            // the backward MIL of the fb check (inside seconds_failure_test)
  FailureChecksParams checks;       // the checks that ran
};

// Runs the bootstrap. The detector must already be loaded (MakeDetector) so that model errors
// come before any frame is read. Warnings go to result.warnings and, if progress is on, stderr.
BootstrapResult RunBootstrap(const BootstrapOptions& o, Detector& detector);

// Tracks CSV of the result (formats/tracks_csv.h): sequence = the video's stem, score = the
// detection score on every row, class, failed (any selected check, or lost), kl_positive,
// kl_negative, lost.
formats::TracksFile ToTracksFile(const BootstrapResult& r);

}  // namespace trajcast::bootstrap

#endif  // TRAJCAST_TOOLCHAIN_BOOTSTRAP_BOOTSTRAP_H_
