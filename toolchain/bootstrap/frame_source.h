// Frames from a video file or a directory of images, optionally resampled to another rate.
//
// Resampling (--fps): output frame j is shown at time j / out_fps; it is the source frame nearest
// in time, round(j * src_fps / out_fps) (nearest neighbour on frame times, no blending). Output
// frame indices, and therefore every frame index the bootstrap writes, count in the output rate.
// Without --fps the output is the source, frame for frame.
#ifndef TRAJCAST_TOOLCHAIN_BOOTSTRAP_FRAME_SOURCE_H_
#define TRAJCAST_TOOLCHAIN_BOOTSTRAP_FRAME_SOURCE_H_

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace trajcast::bootstrap {

// Source frame index shown at output frame `out_index` (both 0-based).
int64_t SourceIndexForOutput(int64_t out_index, double src_fps, double out_fps);
// Number of output frames for n_src source frames: every j whose source index is < n_src.
int64_t ResampledFrameCount(int64_t n_src, double src_fps, double out_fps);

class FrameSource {
 public:
  // `path`: a video file, or a directory of .png/.jpg/.jpeg/.bmp frames in name order.
  // `dir_fps`: the rate of a frame directory (videos report their own). `out_fps` <= 0: no
  // resampling. Throws std::runtime_error naming the path if it is missing or cannot be decoded
  // (the first frame is decoded here).
  FrameSource(const std::string& path, double out_fps, double dir_fps);

  // Next output frame (BGR, 8-bit, 3 channels); false at the end.
  bool Next(cv::Mat* frame);

  int64_t next_index() const { return out_index_; }      // index the next Next() returns
  int64_t last_source_index() const { return last_src_; }  // source index of the last frame
  double source_fps() const { return src_fps_; }
  double fps() const { return out_fps_; }               // output rate
  cv::Size frame_size() const { return size_; }
  int64_t estimated_frames() const { return est_frames_; }  // output frames, -1 if unknown
  std::string stem() const { return stem_; }

 private:
  bool ReadSource(cv::Mat* frame);  // next source frame

  std::string path_, stem_;
  bool is_dir_ = false;
  std::vector<std::string> files_;
  cv::VideoCapture cap_;
  double src_fps_ = 0, out_fps_ = 0;
  bool resample_ = false;
  cv::Size size_;
  int64_t est_frames_ = -1;
  int64_t src_read_ = 0;  // source frames read so far
  int64_t out_index_ = 0;
  int64_t last_src_ = -1;
  cv::Mat held_;          // last source frame read (reused when the output repeats a frame)
  bool have_held_ = false;
  cv::Mat first_;
  bool first_pending_ = false;
};

}  // namespace trajcast::bootstrap

#endif  // TRAJCAST_TOOLCHAIN_BOOTSTRAP_FRAME_SOURCE_H_
