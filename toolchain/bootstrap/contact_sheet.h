// Review output (`--review DIR`), so a person can judge each track quickly:
//   DIR/<sequence>_w<window>_t<track>.jpg   contact sheet per track: crops (with context) at the
//       first, middle and last frame of the window, the path drawn on the first frame (start box
//       green, end box red, the failure test's neighbour crops thin grey), the automatic verdict
//       and both KL divergences;
//   DIR/<sequence>_w<window>.jpg            strip of 6 evenly spaced frames of the window with
//       every track's box and id.
// Files are JPEG (quality kSheetJpegQuality; PNG sheets made a demo's review folders ~100 MB), written
// atomically (PendingFile + cv::imwrite).
#ifndef TRAJCAST_TOOLCHAIN_BOOTSTRAP_CONTACT_SHEET_H_
#define TRAJCAST_TOOLCHAIN_BOOTSTRAP_CONTACT_SHEET_H_

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "toolchain/bootstrap/bootstrap.h"

namespace trajcast::bootstrap {

// Frames of one window kept for review (full-resolution BGR; strip frames downscaled).
struct WindowFrames {
  int window = 0;
  int64_t start = 0;
  cv::Mat first, middle, last;
  int middle_offset = 0, last_offset = 0;  // frame offsets from start
  double strip_scale = 1;                  // strip frame = full frame * strip_scale
  std::vector<cv::Mat> strip;
  std::vector<int> strip_offsets;
};

// Offsets 0..beta at which the strip samples the window (6 values, evenly spaced, 0 and beta).
std::vector<int> StripOffsets(int beta);

cv::Mat RenderTrackSheet(const std::string& sequence, const BootTrack& t, const WindowFrames& w);
cv::Mat RenderWindowStrip(const std::string& sequence, const std::vector<const BootTrack*>& tracks,
                          const WindowFrames& w);

inline constexpr const char* kSheetExtension = ".jpg";
inline constexpr int kSheetJpegQuality = 85;

// Writes an image atomically, in the format its extension names (.jpg at kSheetJpegQuality); throws
// std::runtime_error naming the path on failure.
void WriteImageAtomically(const std::string& path, const cv::Mat& image);

}  // namespace trajcast::bootstrap

#endif  // TRAJCAST_TOOLCHAIN_BOOTSTRAP_CONTACT_SHEET_H_
