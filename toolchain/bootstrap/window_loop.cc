#include "toolchain/bootstrap/window_loop.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

namespace trajcast::bootstrap {
namespace {

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); }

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

}  // namespace

void Warn(BootstrapResult* r, bool progress, const std::string& warning) {
  r->warnings.push_back(warning);
  std::fprintf(stderr, "%strajcast bootstrap: warning: %s\n", progress ? "\n" : "", warning.c_str());
}

WindowLoop::WindowLoop(const BootstrapOptions& o, Detector& detector, BootstrapResult* r)
    : o_(o), detector_(detector), r_(*r), span_(o.beta + 1), review_(!o.review_dir.empty()), checks_(o.checks) {
  checks_.still_frames = std::min(checks_.still_frames, o.beta - 1);
  const double s = r_.mil.track_scale;
  small_size_ = cv::Size(std::max(1, static_cast<int>(std::lround(r_.frame_size.width * s))),
                         std::max(1, static_cast<int>(std::lround(r_.frame_size.height * s))));
  sx_ = static_cast<double>(small_size_.width) / r_.frame_size.width;
  sy_ = static_cast<double>(small_size_.height) / r_.frame_size.height;
  small_all_ = cv::Rect(0, 0, small_size_.width, small_size_.height);
  strip_offsets_ = StripOffsets(o.beta);
}

bool WindowLoop::Frame(const cv::Mat& frame, int64_t index, int64_t source_index) {
  r_.source_index.push_back(source_index);
  r_.frames = index + 1;
  const int pos = static_cast<int>(index % span_);
  if (pos == 0 && o_.end_frame >= 0 && index >= o_.end_frame) {  // past the shard
    DetectForPending(frame, index);  // the same frame the next shard detects on
    return false;
  }
  if (pos == 0 && index < o_.first_frame) {
    window_open_ = false;  // a window of an earlier shard: decoded, not processed
  } else if (pos == 0) {
    StartWindow(frame, index);
  } else if (window_open_ && !active_.empty()) {
    TrackFrame(frame, pos);
  }
  if (review_ && window_open_) KeepReviewFrames(frame, pos);
  if (pos == o_.beta && window_open_) EndWindow(frame, index, pos);
  return true;
}

void WindowLoop::Finish() {
  // The last window of the video: no next window start, so the detector runs on its last frame.
  if (pending_) DetectForPending(pending_frame_, pending_index_);
  if (!window_open_) return;
  const int64_t have = r_.frames % span_;
  r_.dropped_tail_frames = have;
  Warn(&r_, o_.progress,
       "the last window (frame " + std::to_string(r_.frames - have) + ") has only " + std::to_string(have) + " of " +
           std::to_string(span_) + " frames; it is dropped" +
           (r_.windows == 1 ? " (the video is shorter than one window: no trajectories)" : ""));
  --r_.windows;
  if (active_.empty() && r_.windows_without_vehicles > 0 && window_empty_) --r_.windows_without_vehicles;
}

// A new window: detect once, select, start MIL on each vehicle.
void WindowLoop::StartWindow(const cv::Mat& frame, int64_t index) {
  ++r_.windows;
  const int window = static_cast<int>(index / span_);
  active_.clear();
  window_open_ = true;
  const auto td = Clock::now();
  const std::vector<Detection> raw = NonMaxSuppression(detector_.Detect(frame, index), 0.45f);
  std::vector<Detection> dets = SelectVehicles(raw, o_.selection);
  r_.seconds_detect += SecondsSince(td);
  FinalizePending(RedetectBoxes(raw));
  window_tf_.clear();
  grey_before_.release(), grey_end_.release();
  window_empty_ = dets.empty();
  if (dets.empty()) {
    ++r_.windows_without_vehicles;
    Warn(&r_, o_.progress,
         "window " + std::to_string(window) + " (frame " + std::to_string(index) +
             "): no vehicle detected; the window yields no track");
  }
  StartTracks(dets, frame, index, window);
  const auto th = Clock::now();
  for (Active& a : active_) {
    const cv::Rect b = ToPixels(a.track.boxes[0]);
    Accumulate(a.positive, frame, b);
    a.track.negatives = NeighbourBoxes(b, frame.size());
    for (const cv::Rect& n : a.track.negatives) Accumulate(a.negative, frame, n);
    if (a.negative.empty()) a.negative = cv::Mat::zeros(a.positive.size(), CV_64F);
  }
  r_.seconds_failure_test += SecondsSince(th);
  if (review_) {
    wf_ = WindowFrames();
    wf_.window = window;
    wf_.start = index;
    wf_.first = frame;
    wf_.strip_scale = 320.0 / frame.cols;
  }
}

void WindowLoop::StartTracks(const std::vector<Detection>& dets, const cv::Mat& frame, int64_t index, int window) {
  const auto tt = Clock::now();
  const cv::Mat& tf = TrackingFrame(frame);
  for (size_t j = 0; j < dets.size(); ++j) {
    const Detection& d = dets[j];
    Active a;
    // Ids from the window alone, so that shards agree with a whole run (bootstrap.h).
    a.track.track_id = static_cast<int64_t>(window) * o_.selection.max_vehicles + static_cast<int64_t>(j);
    a.track.window = window;
    a.track.start_frame = index;
    a.track.cls = d.cls;
    a.track.score = d.score;
    a.track.boxes.push_back(d.box);
    a.mil = MakeMil(r_.mil);
    active_.push_back(std::move(a));
  }
  // Serial: MIL draws its Haar features with the C library's global rand() at init.
  for (Active& a : active_) {
    const cv::Rect sb = ToTrackingBox(a.track.boxes[0]);
    SeedRng(a.track.track_id, 0);
    a.mil->init(tf, sb & small_all_);
  }
  if (o_.checks.fb && !active_.empty()) window_tf_.push_back(tf.clone());
  r_.seconds_track += SecondsSince(tt);
}

// Inside a window: one MIL update per vehicle.
void WindowLoop::TrackFrame(const cv::Mat& frame, int pos) {
  const auto tt = Clock::now();
  const cv::Mat& tf = TrackingFrame(frame);
  if (o_.checks.fb) window_tf_.push_back(tf.clone());
  if (o_.checks.still && pos == o_.beta - checks_.still_frames) grey_before_ = gray_.clone();
  if (o_.checks.still && pos == o_.beta) grey_end_ = gray_.clone();
  // Serial on purpose: OpenCV 4.6's ClfMilBoost::update keeps its boosting scores in
  // function-local static vectors, so two TrackerMIL::update calls in parallel threads race
  // (the tracks differ from run to run). Each update still uses every core through the
  // parallel_for_ in its Haar feature extraction.
  for (Active& a : active_) {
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
    a.track.boxes.push_back(FromTrackingBox(sb));
  }
  r_.seconds_track += SecondsSince(tt);
  const auto th = Clock::now();
  const int f = o_.failure.frames;
  for (Active& a : active_) {
    if (a.track.lost) continue;
    const cv::Rect b = ToPixels(a.track.boxes.back());
    if (pos < f) Accumulate(a.positive, frame, b);
    if (pos > o_.beta - f) Accumulate(a.end, frame, b);
  }
  r_.seconds_failure_test += SecondsSince(th);
}

void WindowLoop::KeepReviewFrames(const cv::Mat& frame, int pos) {
  if (pos == o_.beta / 2) wf_.middle = frame, wf_.middle_offset = pos;
  if (std::find(strip_offsets_.begin(), strip_offsets_.end(), pos) != strip_offsets_.end()) {
    cv::Mat thumb;
    cv::resize(frame, thumb, cv::Size(), wf_.strip_scale, wf_.strip_scale, cv::INTER_AREA);
    wf_.strip.push_back(thumb);
    wf_.strip_offsets.push_back(pos);
  }
}

// The window is complete: failure checks, keep the tracks; the review sheets follow the redetect.
void WindowLoop::EndWindow(const cv::Mat& frame, int64_t index, int pos) {
  const auto th = Clock::now();
  for (Active& a : active_) JudgeTrack(&a);
  r_.seconds_failure_test += SecondsSince(th);
  pending_first_ = r_.tracks.size();
  for (Active& a : active_) r_.tracks.push_back(std::move(a.track));
  active_.clear();
  window_tf_.clear();
  window_open_ = false;
  pending_ = true;
  pending_frame_ = frame;
  pending_index_ = index;
  if (review_) {
    wf_.last = frame;
    wf_.last_offset = pos;
    pending_wf_ = std::move(wf_);
    wf_ = WindowFrames();
  }
  if (!o_.checks.redetect) FinalizePending({});
}

void WindowLoop::JudgeTrack(Active* a) {
  if (a->end.empty()) a->end = cv::Mat::zeros(a->positive.size(), CV_64F);
  a->track.verdict = DecideFailure(a->positive, a->negative, a->end, o_.failure);
  if (a->track.lost) return;  // MIL's own loss: no check judges it (reported apart)
  if (o_.checks.kl) {
    CheckResult& c = a->track.checks[kCheckKl];
    c.judged = true, c.failed = a->track.verdict.failed;
    c.value = a->track.verdict.kl_positive - a->track.verdict.kl_negative;
  }
  if (o_.checks.still) a->track.checks[kCheckStatic] = StillCheck(a->track.boxes, grey_before_, grey_end_, checks_);
  if (o_.checks.fb && window_tf_.size() == static_cast<size_t>(span_)) ForwardBackward(a);
}

void WindowLoop::ForwardBackward(Active* a) {
  const auto tb = Clock::now();
  const cv::Rect sb = ToTrackingBox(a->track.boxes.back());
  cv::Ptr<cv::TrackerMIL> back = MakeMil(r_.mil);
  SeedRng(a->track.track_id, 1);
  back->init(window_tf_.back(), sb & small_all_);
  bool back_lost = false;
  cv::Rect bb = sb;
  for (int i = span_ - 2; i >= 0 && !back_lost; --i) {
    try {
      back_lost = !back->update(window_tf_[static_cast<size_t>(i)], bb);
    } catch (const cv::Exception&) {
      back_lost = true;
    }
  }
  a->track.checks[kCheckFb] = ForwardBackwardCheck(a->track.boxes.front(), FromTrackingBox(bb), back_lost, o_.checks);
  r_.seconds_fb += SecondsSince(tb);
}

void WindowLoop::FinalizePending(const std::vector<Detection>& next_dets) {
  if (!pending_) return;
  pending_ = false;
  for (size_t i = pending_first_; i < r_.tracks.size(); ++i) {
    BootTrack& t = r_.tracks[i];
    if (o_.checks.redetect && !t.lost) t.checks[kCheckRedetect] = RedetectCheck(t.boxes.back(), next_dets, o_.checks);
    t.flagged = t.lost;
    for (const CheckResult& c : t.checks) t.flagged = t.flagged || (c.judged && c.failed);
  }
  if (review_) WriteReviewSheets();
  pending_frame_.release();
}

void WindowLoop::WriteReviewSheets() {
  namespace fs = std::filesystem;
  const auto tr = Clock::now();
  std::vector<const BootTrack*> window_tracks;
  for (size_t i = pending_first_; i < r_.tracks.size(); ++i) {
    const BootTrack& t = r_.tracks[i];
    window_tracks.push_back(&t);
    WriteImageAtomically((fs::path(o_.review_dir) / (r_.sequence + "_w" + std::to_string(t.window) + "_t" +
                                                      std::to_string(t.track_id) + kSheetExtension))
                             .string(),
                         RenderTrackSheet(r_.sequence, t, pending_wf_));
  }
  WriteImageAtomically(
      (fs::path(o_.review_dir) / (r_.sequence + "_w" + std::to_string(pending_wf_.window) + kSheetExtension)).string(),
      RenderWindowStrip(r_.sequence, window_tracks, pending_wf_));
  pending_wf_ = WindowFrames();
  r_.seconds_review += SecondsSince(tr);
}

void WindowLoop::DetectForPending(const cv::Mat& frame, int64_t index) {
  if (!pending_) return;
  std::vector<Detection> next;
  if (o_.checks.redetect) {
    const auto td = Clock::now();
    next = RedetectBoxes(NonMaxSuppression(detector_.Detect(frame, index), 0.45f));
    r_.seconds_detect += SecondsSince(td);
  }
  FinalizePending(next);
}

std::vector<Detection> WindowLoop::RedetectBoxes(const std::vector<Detection>& raw) const {
  std::vector<Detection> out;
  for (const Detection& d : raw) {
    if (d.score < o_.selection.conf) continue;
    const auto& classes = o_.selection.classes;
    if (std::find(classes.begin(), classes.end(), d.cls) == classes.end()) continue;
    out.push_back(d);
  }
  return out;
}

const cv::Mat& WindowLoop::TrackingFrame(const cv::Mat& frame) {
  cv::cvtColor(frame, gray_, cv::COLOR_BGR2GRAY);
  if (r_.mil.track_scale == 1.0) return gray_;
  cv::resize(gray_, small_, small_size_, 0, 0, cv::INTER_AREA);
  return small_;
}

cv::Rect WindowLoop::ToTrackingBox(const cv::Rect2f& b) const {
  cv::Rect sb = ToPixels(cv::Rect2f(static_cast<float>(b.x * sx_), static_cast<float>(b.y * sy_),
                                    static_cast<float>(b.width * sx_), static_cast<float>(b.height * sy_))) &
                small_all_;
  sb.width = std::max(sb.width, 4), sb.height = std::max(sb.height, 4);
  return sb;
}

cv::Rect2f WindowLoop::FromTrackingBox(const cv::Rect& sb) const {
  return cv::Rect2f(static_cast<float>(sb.x / sx_), static_cast<float>(sb.y / sy_), static_cast<float>(sb.width / sx_),
                    static_cast<float>(sb.height / sy_));
}

void WindowLoop::Accumulate(cv::Mat& acc, const cv::Mat& frame, const cv::Rect& box) const {
  const cv::Mat h = CropHistogram(frame, box, o_.failure);
  if (acc.empty()) {
    acc = h;
  } else {
    acc += h;
  }
}

}  // namespace trajcast::bootstrap
