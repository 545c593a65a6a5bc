#include "toolchain/bootstrap/bootstrap.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "formats/atomic_file.h"
#include "toolchain/bootstrap/frame_source.h"
#include "toolchain/bootstrap/contact_sheet.h"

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

cv::Ptr<cv::TrackerMIL> MakeMil(const MilParams& p) {
  cv::TrackerMIL::Params params;
  params.samplerSearchWinSize = static_cast<float>(p.search_radius);
  params.featureSetNumFeatures = p.num_features;
  params.samplerInitInRadius = static_cast<float>(p.init_radius);
  params.samplerInitMaxNegNum = p.max_negatives;
  return cv::TrackerMIL::create(params);
}

cv::Rect ToPixels(const cv::Rect2f& r) {
  return cv::Rect(static_cast<int>(std::lround(r.x)), static_cast<int>(std::lround(r.y)),
                  static_cast<int>(std::lround(r.width)), static_cast<int>(std::lround(r.height)));
}

// MIL (OpenCV 4.6) draws its Haar features from std::rand() at init and its negative samples from
// a copy of the calling thread's cv::theRNG() taken at init. Seeding both per track before a
// serial init makes the tracks independent of threads and of the order of earlier work.
void SeedRng(int64_t track_id, int pos) {
  const uint64_t seed = 0x9E3779B97F4A7C15ull ^ (static_cast<uint64_t>(track_id) * 1000003u + static_cast<uint64_t>(pos));
  cv::theRNG().state = seed;
  std::srand(static_cast<unsigned>(seed ^ (seed >> 32)));
}

// One vehicle being tracked through the current window.
struct Active {
  BootTrack track;
  cv::Ptr<cv::TrackerMIL> mil;
  cv::Mat positive, negative, end;  // accumulated histogram counts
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
  auto warn = [&](const std::string& w) {
    r.warnings.push_back(w);
    std::fprintf(stderr, "%strajcast bootstrap: warning: %s\n", o.progress ? "\n" : "", w.c_str());
  };
  if (o.fps > src.source_fps() + 1e-6) {
    warn("--fps " + std::to_string(o.fps) + " is above the source rate " + std::to_string(src.source_fps()) +
         ": frames are repeated");
  }

  const int span = o.beta + 1;
  const int f = o.failure.frames;
  const double s = r.mil.track_scale;
  const cv::Size small_size(std::max(1, static_cast<int>(std::lround(r.frame_size.width * s))),
                            std::max(1, static_cast<int>(std::lround(r.frame_size.height * s))));
  const double sx = static_cast<double>(small_size.width) / r.frame_size.width;
  const double sy = static_cast<double>(small_size.height) / r.frame_size.height;
  const cv::Rect small_all(0, 0, small_size.width, small_size.height);
  const std::vector<int> strip_offsets = StripOffsets(o.beta);
  const bool review = !o.review_dir.empty();

  std::vector<Active> active;
  WindowFrames wf;
  bool window_open = false;
  bool window_empty = false;
  Progress progress(o.progress, src.estimated_frames());
  Prefetcher prefetch(src, o.prefetch);
  cv::Mat gray, small;

  auto tracking_frame = [&](const cv::Mat& frame) -> const cv::Mat& {
    cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
    if (s == 1.0) return gray;
    cv::resize(gray, small, small_size, 0, 0, cv::INTER_AREA);
    return small;
  };
  auto accumulate = [&](cv::Mat& acc, const cv::Mat& frame, const cv::Rect& box) {
    const cv::Mat h = CropHistogram(frame, box, o.failure);
    if (acc.empty()) {
      acc = h;
    } else {
      acc += h;
    }
  };

  // The fb check's tracking frames of the current window, and the static check's grey frames.
  std::vector<cv::Mat> window_tf;
  cv::Mat grey_before, grey_end;
  FailureChecksParams checks = o.checks;  // --static-frames beyond the window: beta - 1
  checks.still_frames = std::min(checks.still_frames, o.beta - 1);
  const int still_k = checks.still_frames;
  // Tracks of the window that just ended wait for the detection at the next frame (redetect).
  size_t pending_first = 0;
  bool pending = false;
  cv::Mat pending_frame;
  int64_t pending_index = 0;
  WindowFrames pending_wf;
  auto redetect_boxes = [&](const std::vector<Detection>& raw) {
    std::vector<Detection> out;
    for (const Detection& d : raw) {
      if (d.score < o.selection.conf) continue;
      if (std::find(o.selection.classes.begin(), o.selection.classes.end(), d.cls) == o.selection.classes.end()) continue;
      out.push_back(d);
    }
    return out;
  };
  // Redetect verdicts from `next_dets`, the combined flag, then the review sheets of the window.
  auto finalize_pending = [&](const std::vector<Detection>& next_dets) {
    if (!pending) return;
    pending = false;
    for (size_t i = pending_first; i < r.tracks.size(); ++i) {
      BootTrack& t = r.tracks[i];
      if (o.checks.redetect && !t.lost) t.checks[kCheckRedetect] = RedetectCheck(t.boxes.back(), next_dets, o.checks);
      t.flagged = t.lost;
      for (const CheckResult& c : t.checks) t.flagged = t.flagged || (c.judged && c.failed);
    }
    if (review) {
      const auto tr = Clock::now();
      std::vector<const BootTrack*> window_tracks;
      for (size_t i = pending_first; i < r.tracks.size(); ++i) {
        const BootTrack& t = r.tracks[i];
        window_tracks.push_back(&t);
        WriteImageAtomically((std::filesystem::path(o.review_dir) / (r.sequence + "_w" + std::to_string(t.window) +
                                                                   "_t" + std::to_string(t.track_id) + kSheetExtension))
                                 .string(),
                             RenderTrackSheet(r.sequence, t, pending_wf));
      }
      WriteImageAtomically((std::filesystem::path(o.review_dir) /
                            (r.sequence + "_w" + std::to_string(pending_wf.window) + kSheetExtension))
                               .string(),
                           RenderWindowStrip(r.sequence, window_tracks, pending_wf));
      pending_wf = WindowFrames();
      r.seconds_review += Seconds(tr, Clock::now());
    }
    pending_frame.release();
  };
  auto detect_for_pending = [&](const cv::Mat& frame, int64_t index) {
    if (!pending) return;
    std::vector<Detection> next;
    if (o.checks.redetect) {
      const auto td = Clock::now();
      next = redetect_boxes(NonMaxSuppression(detector.Detect(frame, index), 0.45f));
      r.seconds_detect += Seconds(td, Clock::now());
    }
    finalize_pending(next);
  };

  Prefetcher::Item item;
  while (true) {
    const auto t0 = Clock::now();
    if (!prefetch.Next(&item)) break;
    const auto t1 = Clock::now();
    r.seconds_decode += Seconds(t0, t1);
    const cv::Mat& frame = item.frame;
    r.source_index.push_back(item.source_index);
    r.frames = item.index + 1;
    const int pos = static_cast<int>(item.index % span);

    if (pos == 0 && o.end_frame >= 0 && item.index >= o.end_frame) {  // past the shard
      detect_for_pending(frame, item.index);  // the same frame the next shard detects on
      break;
    }
    if (pos == 0 && item.index < o.first_frame) {
      window_open = false;  // a window of an earlier shard: decoded, not processed
    } else if (pos == 0) {
      // ---- a new window: detect once, select, start MIL on each vehicle ----
      ++r.windows;
      const int window = static_cast<int>(item.index / span);
      active.clear();
      window_open = true;
      const auto td = Clock::now();
      const std::vector<Detection> raw = NonMaxSuppression(detector.Detect(frame, item.index), 0.45f);
      std::vector<Detection> dets = SelectVehicles(raw, o.selection);
      r.seconds_detect += Seconds(td, Clock::now());
      finalize_pending(redetect_boxes(raw));
      window_tf.clear();
      grey_before.release(), grey_end.release();
      window_empty = dets.empty();
      if (dets.empty()) {
        ++r.windows_without_vehicles;
        warn("window " + std::to_string(window) + " (frame " + std::to_string(item.index) +
             "): no vehicle detected; the window yields no track");
      }
      const auto tt = Clock::now();
      const cv::Mat& tf = tracking_frame(frame);
      for (size_t j = 0; j < dets.size(); ++j) {
        const Detection& d = dets[j];
        Active a;
        // Ids from the window alone, so that shards agree with a whole run (bootstrap.h).
        a.track.track_id = static_cast<int64_t>(window) * o.selection.max_vehicles + static_cast<int64_t>(j);
        a.track.window = window;
        a.track.start_frame = item.index;
        a.track.cls = d.cls;
        a.track.score = d.score;
        a.track.boxes.push_back(d.box);
        a.mil = MakeMil(r.mil);
        active.push_back(std::move(a));
      }
      // Serial: MIL draws its Haar features with the C library's global rand() at init.
      for (Active& a : active) {
        const cv::Rect2f& b = a.track.boxes[0];
        cv::Rect sb = ToPixels(cv::Rect2f(static_cast<float>(b.x * sx), static_cast<float>(b.y * sy),
                                          static_cast<float>(b.width * sx), static_cast<float>(b.height * sy))) &
                      small_all;
        sb.width = std::max(sb.width, 4), sb.height = std::max(sb.height, 4);
        SeedRng(a.track.track_id, 0);
        a.mil->init(tf, sb & small_all);
      }
      if (o.checks.fb && !active.empty()) window_tf.push_back(tf.clone());
      r.seconds_track += Seconds(tt, Clock::now());
      const auto th = Clock::now();
      for (Active& a : active) {
        const cv::Rect b = ToPixels(a.track.boxes[0]);
        accumulate(a.positive, frame, b);
        a.track.negatives = NeighbourBoxes(b, frame.size());
        for (const cv::Rect& n : a.track.negatives) accumulate(a.negative, frame, n);
        if (a.negative.empty()) a.negative = cv::Mat::zeros(a.positive.size(), CV_64F);
      }
      r.seconds_failure_test += Seconds(th, Clock::now());
      if (review) {
        wf = WindowFrames();
        wf.window = window;
        wf.start = item.index;
        wf.first = frame;
        wf.strip_scale = 320.0 / frame.cols;
      }
    } else if (window_open && !active.empty()) {
      // ---- inside a window: one MIL update per vehicle, in parallel ----
      const auto tt = Clock::now();
      const cv::Mat& tf = tracking_frame(frame);
      if (o.checks.fb) window_tf.push_back(tf.clone());
      if (o.checks.still && pos == o.beta - still_k) grey_before = gray.clone();
      if (o.checks.still && pos == o.beta) grey_end = gray.clone();
      // Serial on purpose: OpenCV 4.6's ClfMilBoost::update keeps its boosting scores in
      // function-local static vectors, so two TrackerMIL::update calls in parallel threads race
      // (the tracks differ from run to run). Each update still uses every core through the
      // parallel_for_ in its Haar feature extraction.
      for (Active& a : active) {
        if (a.track.lost) continue;
        cv::Rect sb;
        bool ok = false;
        try {
          ok = a.mil->update(tf, sb);
        } catch (const cv::Exception&) {
          ok = false;
        }
        if (!ok) {
          a.track.lost = true;
          continue;
        }
        a.track.boxes.emplace_back(static_cast<float>(sb.x / sx), static_cast<float>(sb.y / sy),
                                   static_cast<float>(sb.width / sx), static_cast<float>(sb.height / sy));
      }
      r.seconds_track += Seconds(tt, Clock::now());
      const auto th = Clock::now();
      for (Active& a : active) {
        if (a.track.lost) continue;
        const cv::Rect b = ToPixels(a.track.boxes.back());
        if (pos < f) accumulate(a.positive, frame, b);
        if (pos > o.beta - f) accumulate(a.end, frame, b);
      }
      r.seconds_failure_test += Seconds(th, Clock::now());
    }
    if (review && window_open) {
      if (pos == o.beta / 2) wf.middle = frame, wf.middle_offset = pos;
      if (std::find(strip_offsets.begin(), strip_offsets.end(), pos) != strip_offsets.end()) {
        cv::Mat thumb;
        cv::resize(frame, thumb, cv::Size(), wf.strip_scale, wf.strip_scale, cv::INTER_AREA);
        wf.strip.push_back(thumb);
        wf.strip_offsets.push_back(pos);
      }
    }
    if (pos == o.beta && window_open) {
      // ---- the window is complete: failure test, keep the tracks, review sheets ----
      const auto th = Clock::now();
      for (Active& a : active) {
        if (a.end.empty()) a.end = cv::Mat::zeros(a.positive.size(), CV_64F);
        a.track.verdict = DecideFailure(a.positive, a.negative, a.end, o.failure);
        if (a.track.lost) continue;  // MIL's own loss: no check judges it (reported apart)
        if (o.checks.kl) {
          CheckResult& c = a.track.checks[kCheckKl];
          c.judged = true, c.failed = a.track.verdict.failed;
          c.value = a.track.verdict.kl_positive - a.track.verdict.kl_negative;
        }
        if (o.checks.still) a.track.checks[kCheckStatic] = StillCheck(a.track.boxes, grey_before, grey_end, checks);
        if (o.checks.fb && window_tf.size() == static_cast<size_t>(span)) {
          // Backwards from the last box to the window's first frame, with a MIL of its own.
          const auto tb = Clock::now();
          const cv::Rect2f& e = a.track.boxes.back();
          cv::Rect sb = ToPixels(cv::Rect2f(static_cast<float>(e.x * sx), static_cast<float>(e.y * sy),
                                            static_cast<float>(e.width * sx), static_cast<float>(e.height * sy))) &
                        small_all;
          sb.width = std::max(sb.width, 4), sb.height = std::max(sb.height, 4);
          cv::Ptr<cv::TrackerMIL> back = MakeMil(r.mil);
          SeedRng(a.track.track_id, 1);
          back->init(window_tf.back(), sb & small_all);
          bool back_lost = false;
          cv::Rect bb = sb;
          for (int i = span - 2; i >= 0 && !back_lost; --i) {
            try {
              back_lost = !back->update(window_tf[static_cast<size_t>(i)], bb);
            } catch (const cv::Exception&) {
              back_lost = true;
            }
          }
          const cv::Rect2f back_end(static_cast<float>(bb.x / sx), static_cast<float>(bb.y / sy),
                                    static_cast<float>(bb.width / sx), static_cast<float>(bb.height / sy));
          a.track.checks[kCheckFb] = ForwardBackwardCheck(a.track.boxes.front(), back_end, back_lost, o.checks);
          r.seconds_fb += Seconds(tb, Clock::now());
        }
      }
      r.seconds_failure_test += Seconds(th, Clock::now());
      pending_first = r.tracks.size();
      for (Active& a : active) r.tracks.push_back(std::move(a.track));
      active.clear();
      window_tf.clear();
      window_open = false;
      pending = true;
      pending_frame = frame;
      pending_index = item.index;
      if (review) {
        wf.last = frame;
        wf.last_offset = pos;
        pending_wf = std::move(wf);
        wf = WindowFrames();
      }
      if (!o.checks.redetect) finalize_pending({});
    }
    progress.Update(r.frames);
  }
  progress.Update(r.frames, true);
  // The last window of the video: no next window start, so the detector runs on its last frame.
  if (pending) detect_for_pending(pending_frame, pending_index);
  if (window_open) {
    const int64_t have = r.frames % span;
    r.dropped_tail_frames = have;
    warn("the last window (frame " + std::to_string(r.frames - have) + ") has only " + std::to_string(have) +
         " of " + std::to_string(span) + " frames; it is dropped" +
         (r.windows == 1 ? " (the video is shorter than one window: no trajectories)" : ""));
    --r.windows;
    if (active.empty() && r.windows_without_vehicles > 0 && window_empty) --r.windows_without_vehicles;
  }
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
