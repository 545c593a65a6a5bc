// Checks beside the paper's KL histogram test (failure_test.h), each selectable with
// `--failure-checks` (a comma list of kl, redetect, fb, static) and each scored on its own
// (scoring.h). A track is flagged (`failed` in the tracks CSV) when any selected check flags it, or
// when MIL itself reports the target lost (then no check judges it: the track has no end).
//
// - kl:       the paper's test (failure_test.h).
// - redetect: re-detection at the window's end. The detector already runs at the start of the next
//   window, which is the frame right after the window's last one (t_k + beta + 1; one frame, 1/fps
//   s, later, so a vehicle moves by about one frame's motion). Its boxes of the selected classes
//   with score >= --conf are compared with the track's last box: found if IoU >= redetect_iou, or
//   if each box's centre lies inside the other (MIL keeps the start box's size, so a vehicle that
//   grows in the image falls below the IoU while the box still sits on it); failed if none is found. At the end of the video (no next
//   window start) the detector runs once on the last frame itself. Costs no MIL time.
// - fb:       forward-backward. A second MIL is started on the window's last frame with the
//   track's last box and tracked backwards to the window's first frame: failed if it ends more
//   than fb_frac x the start box width from the start box centre, or if it is lost. Doubles the
//   MIL time (README.md, "Failure checks").
// - static:   a box that stops while the scene moves, or stops at the image edge. Over the last
//   still_frames frames: "stopped" = the box centre moved at most still_px; the grey frames at the
//   two ends of that span give scene = mean |difference| over the whole frame and box = mean
//   |difference| inside the last box. Failed if stopped and (the box is within edge_px of the left
//   or right image edge, or scene >= still_scene and box >= still_change x scene): what the box
//   covers changes like the moving scene, so it is not a vehicle that keeps its place in the
//   image (a lead car at the same speed keeps its own pixels).
#ifndef TRAJCAST_TOOLCHAIN_BOOTSTRAP_FAILURE_CHECKS_H_
#define TRAJCAST_TOOLCHAIN_BOOTSTRAP_FAILURE_CHECKS_H_

#include <opencv2/core.hpp>

#include <array>
#include <string>
#include <vector>

#include "toolchain/bootstrap/detector.h"
#include "toolchain/bootstrap/options.h"

namespace trajcast::bootstrap {

enum Check { kCheckKl = 0, kCheckRedetect = 1, kCheckFb = 2, kCheckStatic = 3, kNumChecks = 4 };
const char* CheckName(int check);  // "kl", "redetect", "fb", "static"
bool CheckSelected(const FailureChecksParams& p, int check);

// ParseFailureChecks, FailureChecksText, CheckFailureChecksParams: options.h.

struct CheckResult {
  bool judged = false;  // the check ran on this track (selected, track not lost)
  bool failed = false;
  double value = 0;     // kl: kl_positive - kl_negative; redetect: best IoU; fb: error px; static: motion px
};

float BoxIou(const cv::Rect2f& a, const cv::Rect2f& b);

// redetect: `dets` are the detector's boxes at the frame after the window (already filtered).
CheckResult RedetectCheck(const cv::Rect2f& end_box, const std::vector<Detection>& dets, const FailureChecksParams& p);

// fb: `back_end` = where the backward MIL ended (on the window's first frame); `back_lost` when
// the backward MIL lost the target.
CheckResult ForwardBackwardCheck(const cv::Rect2f& start_box, const cv::Rect2f& back_end, bool back_lost,
                                 const FailureChecksParams& p);

// static: `boxes` is the whole track (full-resolution pixels); `grey_before` and `grey_end` are
// the full-resolution grey frames still_frames before the last and the last. Not judged when the
// track is shorter than still_frames + 1 boxes.
struct StillDetail {
  double motion_px = 0, box_change = 0, scene_change = 0;
  bool at_edge = false;
};
CheckResult StillCheck(const std::vector<cv::Rect2f>& boxes, const cv::Mat& grey_before, const cv::Mat& grey_end,
                       const FailureChecksParams& p, StillDetail* detail = nullptr);

}  // namespace trajcast::bootstrap

#endif  // TRAJCAST_TOOLCHAIN_BOOTSTRAP_FAILURE_CHECKS_H_
