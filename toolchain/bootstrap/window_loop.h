// Internal to trajcast_bootstrap: the window loop of RunBootstrap (bootstrap.h describes the
// windows, shards and threads), fed one decoded frame at a time. It detects at each window start,
// tracks every selected vehicle with MIL through the window, runs the failure checks when the
// window ends, and writes the window's review sheets once the redetect check has seen the next
// window's first frame.
#ifndef TRAJCAST_TOOLCHAIN_BOOTSTRAP_WINDOW_LOOP_H_
#define TRAJCAST_TOOLCHAIN_BOOTSTRAP_WINDOW_LOOP_H_

#include <opencv2/core.hpp>
#include <opencv2/video/tracking.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "toolchain/bootstrap/bootstrap.h"
#include "toolchain/bootstrap/contact_sheet.h"

namespace trajcast::bootstrap {

// Adds a warning to the result and prints it (on a line of its own when a progress bar is drawn).
void Warn(BootstrapResult* r, bool progress, const std::string& warning);

class WindowLoop {
 public:
  // r: sequence, frame_size, mil and checks already set; the loop adds tracks, counts and times.
  WindowLoop(const BootstrapOptions& o, Detector& detector, BootstrapResult* r);
  // One output frame; false once past the shard's end (nothing more to read).
  bool Frame(const cv::Mat& frame, int64_t index, int64_t source_index);
  // After the last frame: the last window's redetect and sheets, and an incomplete window dropped.
  void Finish();

 private:
  // One vehicle being tracked through the current window.
  struct Active {
    BootTrack track;
    cv::Ptr<cv::TrackerMIL> mil;
    cv::Mat positive, negative, end;  // accumulated histogram counts
  };

  void StartWindow(const cv::Mat& frame, int64_t index);
  void StartTracks(const std::vector<Detection>& dets, const cv::Mat& frame, int64_t index, int window);
  void TrackFrame(const cv::Mat& frame, int pos);
  void KeepReviewFrames(const cv::Mat& frame, int pos);
  void EndWindow(const cv::Mat& frame, int64_t index, int pos);
  void JudgeTrack(Active* a);
  // The fb check: MIL backwards from the last box to the window's first frame.
  void ForwardBackward(Active* a);
  // Redetect verdicts from `next_dets`, the combined flag, then the review sheets of the window.
  void FinalizePending(const std::vector<Detection>& next_dets);
  void WriteReviewSheets();
  void DetectForPending(const cv::Mat& frame, int64_t index);
  std::vector<Detection> RedetectBoxes(const std::vector<Detection>& raw) const;
  const cv::Mat& TrackingFrame(const cv::Mat& frame);
  cv::Rect ToTrackingBox(const cv::Rect2f& full) const;     // full-resolution box -> tracking frame
  cv::Rect2f FromTrackingBox(const cv::Rect& small) const;  // and back
  void Accumulate(cv::Mat& acc, const cv::Mat& frame, const cv::Rect& box) const;

  const BootstrapOptions& o_;
  Detector& detector_;
  BootstrapResult& r_;
  const int span_;                // frames per window: beta + 1
  const bool review_;
  FailureChecksParams checks_;    // --static-frames beyond the window: beta - 1
  cv::Size small_size_;           // the tracking frame's
  cv::Rect small_all_;
  double sx_ = 1, sy_ = 1;        // tracking frame / full frame
  std::vector<int> strip_offsets_;

  std::vector<Active> active_;
  WindowFrames wf_;
  bool window_open_ = false, window_empty_ = false;
  cv::Mat gray_, small_;
  std::vector<cv::Mat> window_tf_;  // the fb check's tracking frames of the current window
  cv::Mat grey_before_, grey_end_;  // the static check's grey frames
  // Tracks of the window that just ended wait for the detection at the next frame (redetect).
  size_t pending_first_ = 0;
  bool pending_ = false;
  cv::Mat pending_frame_;
  int64_t pending_index_ = 0;
  WindowFrames pending_wf_;
};

}  // namespace trajcast::bootstrap

#endif  // TRAJCAST_TOOLCHAIN_BOOTSTRAP_WINDOW_LOOP_H_
