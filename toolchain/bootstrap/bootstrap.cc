#include "toolchain/bootstrap/bootstrap.h"

#include <opencv2/imgproc.hpp>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "formats/atomic_file.h"
#include "toolchain/bootstrap/frame_source.h"
#include "toolchain/bootstrap/window_loop.h"

namespace trajcast::bootstrap {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

float Iou(const cv::Rect2f& a, const cv::Rect2f& b) {
  const float inter = (a & b).area();
  const float uni = a.area() + b.area() - inter;
  return uni > 0 ? inter / uni : 0.f;
}

// Decodes frames ahead of the pipeline in a thread of its own (bounded queue).
class Prefetcher {
 public:
  struct Item {
    cv::Mat frame;
    int64_t index = 0, source_index = 0;
  };
  Prefetcher(FrameSource& src, bool threaded) : src_(src), threaded_(threaded) {
    if (threaded_) thread_ = std::thread([this] { Loop(); });
  }
  ~Prefetcher() {
    {
      std::lock_guard<std::mutex> lock(m_);
      stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }
  bool Next(Item* item) {
    if (!threaded_) return ReadOne(item);
    std::unique_lock<std::mutex> lock(m_);
    cv_.wait(lock, [&] { return !queue_.empty() || done_; });
    if (queue_.empty()) {
      if (error_) std::rethrow_exception(error_);
      return false;
    }
    *item = std::move(queue_.front());
    queue_.pop_front();
    cv_.notify_all();
    return true;
  }

 private:
  static constexpr size_t kDepth = 4;
  bool ReadOne(Item* item) {
    item->index = src_.next_index();
    if (!src_.Next(&item->frame)) return false;
    item->source_index = src_.last_source_index();
    return true;
  }
  void Loop() {
    try {
      while (true) {
        {
          std::unique_lock<std::mutex> lock(m_);
          cv_.wait(lock, [&] { return queue_.size() < kDepth || stop_; });
          if (stop_) break;
        }
        Item item;
        if (!ReadOne(&item)) break;
        std::lock_guard<std::mutex> lock(m_);
        queue_.push_back(std::move(item));
        cv_.notify_all();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(m_);
      error_ = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(m_);
    done_ = true;
    cv_.notify_all();
  }
  FrameSource& src_;
  bool threaded_;
  std::thread thread_;
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<Item> queue_;
  bool done_ = false, stop_ = false;
  std::exception_ptr error_;
};

// Progress bar on stderr: redrawn in place on a terminal, a line every ~10 % otherwise.
class Progress {
 public:
  Progress(bool on, int64_t total) : on_(on), total_(total), tty_(isatty(2) != 0), start_(Clock::now()) {}
  void Update(int64_t done, bool final_call = false) {
    if (!on_) return;
    const auto now = Clock::now();
    const double el = Seconds(start_, now);
    if (!final_call) {
      if (tty_ && Seconds(last_, now) < 0.2) return;
      if (!tty_) {
        const int64_t step = total_ > 0 ? std::max<int64_t>(1, total_ / 10) : 100;
        if (done < next_line_) return;
        next_line_ = done + step;
      }
    }
    last_ = now;
    const double fps = el > 0 ? static_cast<double>(done) / el : 0;
    char line[160];
    if (total_ > 0) {
      const int width = 30;
      const int filled = static_cast<int>(std::min<int64_t>(width, width * done / total_));
      const double eta = fps > 0 ? static_cast<double>(std::max<int64_t>(0, total_ - done)) / fps : 0;
      std::snprintf(line, sizeof line, "bootstrap [%.*s%.*s] %lld/%lld frames  %.1f fps  ETA %.0f s", filled,
                    "##############################", width - filled, "..............................",
                    static_cast<long long>(done), static_cast<long long>(total_), fps, eta);
    } else {
      std::snprintf(line, sizeof line, "bootstrap %lld frames  %.1f fps", static_cast<long long>(done), fps);
    }
    std::fprintf(stderr, tty_ ? "\r%s\033[K%s" : "%s%s", line, final_call || !tty_ ? "\n" : "");
  }

 private:
  bool on_;
  int64_t total_;
  bool tty_;
  Clock::time_point start_, last_{};
  int64_t next_line_ = 0;
};

}  // namespace

std::vector<Detection> SelectVehicles(const std::vector<Detection>& dets, const SelectionParams& p) {
  std::vector<Detection> keep;
  for (const Detection& d : dets) {
    if (std::find(p.classes.begin(), p.classes.end(), d.cls) == p.classes.end()) continue;
    if (d.score < p.conf) continue;
    if (d.box.width < static_cast<float>(p.min_box.width) || d.box.height < static_cast<float>(p.min_box.height)) {
      continue;
    }
    keep.push_back(d);
  }
  std::stable_sort(keep.begin(), keep.end(), [](const Detection& a, const Detection& b) { return a.score > b.score; });
  std::vector<Detection> unique;
  for (const Detection& d : keep) {
    bool dup = false;
    for (const Detection& u : unique) dup = dup || Iou(u.box, d.box) > p.nms_iou;
    if (!dup) unique.push_back(d);
  }
  std::stable_sort(unique.begin(), unique.end(), [](const Detection& a, const Detection& b) {
    if (a.box.area() != b.box.area()) return a.box.area() > b.box.area();
    return a.score > b.score;
  });
  if (unique.size() > static_cast<size_t>(std::max(0, p.max_vehicles))) unique.resize(static_cast<size_t>(p.max_vehicles));
  return unique;
}

std::vector<int64_t> WindowStarts(int64_t n_frames, int beta) {
  std::vector<int64_t> starts;
  for (int64_t t = 0; t + beta < n_frames; t += beta + 1) starts.push_back(t);
  return starts;
}

void CheckOptions(const BootstrapOptions& o) {
  if (o.beta < 2) throw std::runtime_error("--beta must be >= 2");
  if (o.alpha < 1 || o.alpha >= o.beta) throw std::runtime_error("--alpha must be in 1..beta-1");
  if (o.selection.max_vehicles < 1) throw std::runtime_error("--max-vehicles must be >= 1");
  if (o.selection.classes.empty()) throw std::runtime_error("--classes must name at least one class");
  if (!(o.selection.conf >= 0 && o.selection.conf <= 1)) throw std::runtime_error("--conf must be in 0..1");
  if (o.selection.min_box.width < 1 || o.selection.min_box.height < 1) {
    throw std::runtime_error("--min-box must be at least 1x1");
  }
  if (o.fps < 0 || !std::isfinite(o.fps)) throw std::runtime_error("--fps must be > 0");
  if (!(o.mil.track_scale >= 0 && o.mil.track_scale <= 1)) {
    throw std::runtime_error("--track-scale must be in (0, 1], or 0 for automatic");
  }
  if (o.mil.track_width < 32) throw std::runtime_error("--track-width must be >= 32");
  if (o.mil.search_radius != 0 && o.mil.search_radius < 2) throw std::runtime_error("--mil-search must be >= 2 (0: automatic)");
  if (o.sequence.find(',') != std::string::npos) throw std::runtime_error("--sequence must not contain commas");
  // OpenCV 4.6's MIL boosts over a fixed 250 features (ClfMilBoost::Params::_numFeat) whatever
  // featureSetNumFeatures says; fewer features make it read past its feature matrix.
  if (o.mil.num_features < 250) throw std::runtime_error("--mil-features must be >= 250 (OpenCV 4.6 MIL)");
  if (o.mil.init_radius < 1) throw std::runtime_error("--mil-pos-radius must be >= 1");
  if (o.mil.max_negatives < 4) throw std::runtime_error("--mil-negatives must be >= 4");
  if (o.threads < 1) throw std::runtime_error("--threads must be >= 1");
  if (o.first_frame < 0) throw std::runtime_error("--frames: the first frame must be >= 0");
  if (o.end_frame >= 0 && o.end_frame < o.first_frame) {
    throw std::runtime_error("--frames A:B: B must be >= A");
  }
  CheckFailureTestParams(o.failure);
  CheckFailureChecksParams(o.checks);
  if (2 * o.failure.frames > o.beta + 1) throw std::runtime_error("--kl-frames must be at most (beta + 1) / 2");
}

MilParams EffectiveMilParams(const MilParams& p, int frame_width) {
  MilParams e = p;
  if (e.track_scale <= 0) e.track_scale = std::min(1.0, static_cast<double>(e.track_width) / std::max(1, frame_width));
  if (e.search_radius <= 0) e.search_radius = std::max(2, static_cast<int>(std::lround(25 * e.track_scale)));
  return e;
}

BootstrapResult RunBootstrap(const BootstrapOptions& o, Detector& detector) {
  CheckOptions(o);
  // OpenCV's own worker threads (TBB here): MIL's feature extraction, resizing, the detector.
  struct RestoreThreads {
    int n = cv::getNumThreads();
    ~RestoreThreads() { cv::setNumThreads(n); }
  } restore_threads;
  cv::setNumThreads(o.threads);
  const auto t_start = Clock::now();
  if (!o.review_dir.empty()) formats::EnsureDirectory(o.review_dir);
  FrameSource src(o.video, o.fps, o.dir_fps);
  BootstrapResult r;
  r.sequence = o.sequence.empty() ? src.stem() : o.sequence;
  r.mil = EffectiveMilParams(o.mil, src.frame_size().width);
  r.frame_size = src.frame_size();
  r.fps = src.fps();
  r.checks = o.checks;
  r.checks.still_frames = std::min(r.checks.still_frames, o.beta - 1);
  r.source_fps = src.source_fps();
  if (o.fps > src.source_fps() + 1e-6) {
    Warn(&r, o.progress,
         "--fps " + std::to_string(o.fps) + " is above the source rate " + std::to_string(src.source_fps()) +
             ": frames are repeated");
  }
  WindowLoop loop(o, detector, &r);
  Progress progress(o.progress, src.estimated_frames());
  Prefetcher prefetch(src, o.prefetch);
  Prefetcher::Item item;
  while (true) {
    const auto t0 = Clock::now();
    if (!prefetch.Next(&item)) break;
    r.seconds_decode += Seconds(t0, Clock::now());
    if (!loop.Frame(item.frame, item.index, item.source_index)) break;
    progress.Update(r.frames);
  }
  progress.Update(r.frames, true);
  loop.Finish();
  r.seconds_total = Seconds(t_start, Clock::now());
  return r;
}

formats::TracksFile ToTracksFile(const BootstrapResult& r) {
  formats::TracksFile file;
  file.has_score = file.has_class = file.has_failed = file.has_kl = file.has_lost = true;
  for (const BootTrack& t : r.tracks) {
    formats::Track out;
    out.sequence = r.sequence;
    out.track_id = t.track_id;
    out.cls = t.cls;
    out.failed = t.flagged;
    out.lost = t.lost;
    out.kl_positive = static_cast<float>(t.verdict.kl_positive);
    out.kl_negative = static_cast<float>(t.verdict.kl_negative);
    for (size_t i = 0; i < t.boxes.size(); ++i) {
      const cv::Rect2f& b = t.boxes[i];
      formats::Observation ob;
      ob.frame = t.start_frame + static_cast<int64_t>(i);
      ob.cx = b.x + b.width / 2, ob.cy = b.y + b.height / 2, ob.w = b.width, ob.h = b.height;
      ob.score = t.score;
      out.observations.push_back(ob);
    }
    file.tracks.push_back(std::move(out));
  }
  return file;
}

}  // namespace trajcast::bootstrap
