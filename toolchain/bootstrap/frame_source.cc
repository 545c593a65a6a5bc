#include "toolchain/bootstrap/frame_source.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

namespace trajcast::bootstrap {

int64_t SourceIndexForOutput(int64_t out_index, double src_fps, double out_fps) {
  return static_cast<int64_t>(std::llround(static_cast<double>(out_index) * src_fps / out_fps));
}

int64_t ResampledFrameCount(int64_t n_src, double src_fps, double out_fps) {
  if (n_src <= 0) return 0;
  // Largest j with round(j * src/out) <= n_src - 1; scan from the estimate (rounding edges).
  int64_t j = static_cast<int64_t>(std::floor(static_cast<double>(n_src) * out_fps / src_fps)) + 2;
  while (j > 0 && SourceIndexForOutput(j - 1, src_fps, out_fps) >= n_src) --j;
  return j;
}

namespace {
// A file that is not a video must give one line (ours), not OpenCV's, FFmpeg's and GStreamer's
// diagnostics: OpenCV's own log is silenced, FFmpeg's log level is set to quiet (read once, when
// OpenCV's FFmpeg backend starts; an OPENCV_FFMPEG_LOGLEVEL the user set is kept), and files are
// opened with the FFmpeg backend only, so a failure does not fall through to GStreamer.
// TRAJCAST_VIDEO_DEBUG=1 keeps every library's messages.
bool OpenQuietly(cv::VideoCapture& cap, const std::string& path) {
  static const bool debug = [] {
    const char* d = std::getenv("TRAJCAST_VIDEO_DEBUG");
    return d != nullptr && *d != '\0' && *d != '0';
  }();
  if (debug) return cap.open(path);
  setenv("OPENCV_FFMPEG_LOGLEVEL", "-8", 0);  // AV_LOG_QUIET
  const cv::utils::logging::LogLevel old = cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  bool ok = false;
  try {
    ok = cap.open(path, cv::CAP_FFMPEG) && cap.isOpened();
  } catch (const cv::Exception&) {
    ok = false;
  }
  cv::utils::logging::setLogLevel(old);
  return ok;
}

// An empty file is named as such before any decoder sees it.
void ProbeVideoFile(const std::string& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw std::runtime_error("video '" + path + "' cannot be read: " + ec.message());
  if (size == 0) throw std::runtime_error("video '" + path + "' is empty");
}

cv::Mat ToBgr8(const cv::Mat& m) {
  cv::Mat out;
  if (m.channels() == 1) {
    cv::cvtColor(m, out, cv::COLOR_GRAY2BGR);
  } else if (m.channels() == 4) {
    cv::cvtColor(m, out, cv::COLOR_BGRA2BGR);
  } else {
    out = m;
  }
  if (out.depth() != CV_8U) out.convertTo(out, CV_8U, out.depth() == CV_16U ? 1.0 / 257 : 1.0);
  return out;
}
}  // namespace

FrameSource::FrameSource(const std::string& path, double out_fps, double dir_fps) : path_(path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw std::runtime_error("video '" + path + "' does not exist");
  stem_ = fs::path(path).filename().empty() ? fs::path(path).parent_path().stem().string()
                                            : fs::path(path).stem().string();
  is_dir_ = fs::is_directory(path, ec);
  if (is_dir_) {
    for (const auto& e : fs::directory_iterator(path)) {
      std::string ext = e.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
      if (e.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp")) {
        files_.push_back(e.path().string());
      }
    }
    std::sort(files_.begin(), files_.end());
    if (files_.empty()) throw std::runtime_error("frame directory '" + path + "' has no .png/.jpg/.bmp images");
    if (!(dir_fps > 0)) throw std::runtime_error("frame directory '" + path + "': its frame rate must be > 0");
    src_fps_ = dir_fps;
    est_frames_ = static_cast<int64_t>(files_.size());
  } else {
    ProbeVideoFile(path);
    if (!OpenQuietly(cap_, path)) {
      throw std::runtime_error("video '" + path + "' cannot be opened (not a video, or no decoder)");
    }
    src_fps_ = cap_.get(cv::CAP_PROP_FPS);
    if (!(src_fps_ > 0 && src_fps_ < 1000)) {
      throw std::runtime_error("video '" + path + "' reports no frame rate");
    }
    const double n = cap_.get(cv::CAP_PROP_FRAME_COUNT);
    est_frames_ = n > 0 ? static_cast<int64_t>(n) : -1;
  }
  if (!ReadSource(&first_) || first_.empty()) {
    throw std::runtime_error("video '" + path + "': no frame could be decoded");
  }
  first_pending_ = true;
  size_ = first_.size();
  resample_ = out_fps > 0 && std::abs(out_fps - src_fps_) > 1e-6;
  out_fps_ = resample_ ? out_fps : src_fps_;
  if (resample_ && est_frames_ > 0) est_frames_ = ResampledFrameCount(est_frames_, src_fps_, out_fps_);
}

bool FrameSource::ReadSource(cv::Mat* frame) {
  cv::Mat m;
  if (is_dir_) {
    if (src_read_ >= static_cast<int64_t>(files_.size())) return false;
    const std::string& f = files_[static_cast<size_t>(src_read_)];
    m = cv::imread(f, cv::IMREAD_COLOR);
    if (m.empty()) throw std::runtime_error("frame '" + f + "' cannot be decoded");
    if (!size_.empty() && m.size() != size_) {
      throw std::runtime_error("frame '" + f + "' has a different size than the first frame");
    }
  } else {
    if (!cap_.read(m) || m.empty()) return false;
  }
  *frame = ToBgr8(m);
  ++src_read_;
  return true;
}

bool FrameSource::Next(cv::Mat* frame) {
  const int64_t want = resample_ ? SourceIndexForOutput(out_index_, src_fps_, out_fps_) : out_index_;
  // Read source frames until the one at `want` (the first frame was read by the constructor).
  while (!have_held_ || last_src_ < want) {
    cv::Mat m;
    if (first_pending_) {
      m = first_;
      first_pending_ = false;
      first_.release();
    } else if (!ReadSource(&m)) {
      return false;
    }
    held_ = m;
    have_held_ = true;
    ++last_src_;
  }
  // A fresh Mat for each output frame: callers may keep it while the next one is decoded.
  *frame = held_;
  ++out_index_;
  return true;
}

}  // namespace trajcast::bootstrap
