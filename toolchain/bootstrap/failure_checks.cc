#include "toolchain/bootstrap/failure_checks.h"

#include <opencv2/core.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace trajcast::bootstrap {

const char* CheckName(int check) {
  switch (check) {
    case kCheckKl: return "kl";
    case kCheckRedetect: return "redetect";
    case kCheckFb: return "fb";
    case kCheckStatic: return "static";
    default: return "?";
  }
}

bool CheckSelected(const FailureChecksParams& p, int check) {
  switch (check) {
    case kCheckKl: return p.kl;
    case kCheckRedetect: return p.redetect;
    case kCheckFb: return p.fb;
    case kCheckStatic: return p.still;
    default: return false;
  }
}

void ParseFailureChecks(const std::string& list, FailureChecksParams* p) {
  bool sel[kNumChecks] = {false, false, false, false};
  std::stringstream ss(list);
  std::string name;
  int n = 0;
  while (std::getline(ss, name, ',')) {
    int found = -1;
    for (int c = 0; c < kNumChecks; ++c) found = name == CheckName(c) ? c : found;
    if (found < 0) {
      throw std::runtime_error("--failure-checks: unknown check '" + name + "' (kl, redetect, fb, static)");
    }
    if (sel[found]) throw std::runtime_error("--failure-checks: '" + name + "' given twice");
    sel[found] = true;
    ++n;
  }
  if (n == 0) throw std::runtime_error("--failure-checks must name at least one of kl, redetect, fb, static");
  p->kl = sel[kCheckKl], p->redetect = sel[kCheckRedetect], p->fb = sel[kCheckFb], p->still = sel[kCheckStatic];
}

std::string FailureChecksText(const FailureChecksParams& p) {
  std::string s;
  for (int c = 0; c < kNumChecks; ++c) {
    if (CheckSelected(p, c)) s += (s.empty() ? "" : ",") + std::string(CheckName(c));
  }
  return s;
}

void CheckFailureChecksParams(const FailureChecksParams& p) {
  if (!p.kl && !p.redetect && !p.fb && !p.still) {
    throw std::runtime_error("--failure-checks must name at least one of kl, redetect, fb, static");
  }
  if (!(p.redetect_iou > 0 && p.redetect_iou < 1)) throw std::runtime_error("--redetect-iou must be in (0, 1)");
  if (!(p.fb_frac > 0 && std::isfinite(p.fb_frac))) throw std::runtime_error("--fb-frac must be > 0");
  if (p.still_frames < 1) throw std::runtime_error("--static-frames must be >= 1");
  if (!(p.still_px >= 0 && std::isfinite(p.still_px))) throw std::runtime_error("--static-px must be >= 0");
  if (!(p.still_change >= 0 && std::isfinite(p.still_change))) throw std::runtime_error("--static-change must be >= 0");
  if (!(p.still_scene >= 0 && std::isfinite(p.still_scene))) throw std::runtime_error("--static-scene must be >= 0");
  if (p.edge_px < 0) throw std::runtime_error("--edge-px must be >= 0");
}

float BoxIou(const cv::Rect2f& a, const cv::Rect2f& b) {
  const float inter = (a & b).area();
  const float uni = a.area() + b.area() - inter;
  return uni > 0 ? inter / uni : 0.f;
}

CheckResult RedetectCheck(const cv::Rect2f& end_box, const std::vector<Detection>& dets, const FailureChecksParams& p) {
  CheckResult r;
  r.judged = true;
  auto centre_in = [](const cv::Rect2f& a, const cv::Rect2f& b) {  // a's centre inside b
    const float cx = a.x + a.width / 2, cy = a.y + a.height / 2;
    return cx >= b.x && cx <= b.x + b.width && cy >= b.y && cy <= b.y + b.height;
  };
  bool found = false;
  for (const Detection& d : dets) {
    const double iou = BoxIou(end_box, d.box);
    r.value = std::max(r.value, iou);
    // MIL keeps the start box's size, so a vehicle that grows or shrinks in the image drops below
    // the IoU while the box still sits on it: each centre inside the other box counts as found too.
    found = found || iou >= p.redetect_iou || (centre_in(end_box, d.box) && centre_in(d.box, end_box));
  }
  r.failed = !found;
  return r;
}

CheckResult ForwardBackwardCheck(const cv::Rect2f& start_box, const cv::Rect2f& back_end, bool back_lost,
                                 const FailureChecksParams& p) {
  CheckResult r;
  r.judged = true;
  if (back_lost) {
    r.value = -1;
    r.failed = true;
    return r;
  }
  r.value = std::hypot((back_end.x + back_end.width / 2) - (start_box.x + start_box.width / 2),
                       (back_end.y + back_end.height / 2) - (start_box.y + start_box.height / 2));
  r.failed = r.value > p.fb_frac * start_box.width;
  return r;
}

namespace {
double MeanAbsDiff(const cv::Mat& a, const cv::Mat& b, const cv::Rect& roi) {
  const cv::Rect r = roi & cv::Rect(0, 0, a.cols, a.rows);
  if (r.area() <= 0) return 0;
  cv::Mat d;
  cv::absdiff(a(r), b(r), d);
  return cv::mean(d)[0];
}
}  // namespace

CheckResult StillCheck(const std::vector<cv::Rect2f>& boxes, const cv::Mat& grey_before, const cv::Mat& grey_end,
                       const FailureChecksParams& p, StillDetail* detail) {
  CheckResult r;
  StillDetail d;
  const size_t k = static_cast<size_t>(p.still_frames);
  if (boxes.size() < k + 1 || grey_before.empty() || grey_end.empty()) return r;
  CV_Assert(grey_before.type() == CV_8UC1 && grey_end.type() == CV_8UC1 && grey_before.size() == grey_end.size());
  r.judged = true;
  const cv::Rect2f& e = boxes.back();
  const cv::Rect2f& b = boxes[boxes.size() - 1 - k];
  // The largest centre displacement from the span's first box: a box that wanders and comes back
  // has not stopped.
  for (size_t i = boxes.size() - 1 - k; i < boxes.size(); ++i) {
    const cv::Rect2f& c = boxes[i];
    d.motion_px = std::max(d.motion_px, static_cast<double>(std::hypot((c.x + c.width / 2) - (b.x + b.width / 2),
                                                                        (c.y + c.height / 2) - (b.y + b.height / 2))));
  }
  const cv::Rect box(static_cast<int>(std::floor(e.x)), static_cast<int>(std::floor(e.y)),
                     static_cast<int>(std::ceil(e.width)), static_cast<int>(std::ceil(e.height)));
  d.box_change = MeanAbsDiff(grey_before, grey_end, box);
  d.scene_change = MeanAbsDiff(grey_before, grey_end, cv::Rect(0, 0, grey_end.cols, grey_end.rows));
  const double w = grey_end.cols;
  d.at_edge = e.x <= p.edge_px || e.x + e.width >= w - p.edge_px;
  const bool stopped = d.motion_px <= p.still_px;
  r.value = d.motion_px;
  r.failed = stopped && (d.at_edge || (d.scene_change >= p.still_scene && d.box_change >= p.still_change * d.scene_change));
  if (detail) *detail = d;
  return r;
}

}  // namespace trajcast::bootstrap
