#include "toolchain/bootstrap/failure_test.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <stdexcept>

namespace trajcast::bootstrap {

void CheckFailureTestParams(const FailureTestParams& p) {
  if (p.frames < 1) throw std::runtime_error("--kl-frames must be >= 1");
  if (p.space != "hsv" && p.space != "bgr") throw std::runtime_error("--hist-space must be hsv or bgr");
  if (p.bins < 2 || p.bins > 64) throw std::runtime_error("--hist-bins must be in 2..64");
  if (!(p.epsilon > 0 && p.epsilon < 1)) throw std::runtime_error("--kl-epsilon must be in (0, 1)");
  if (!std::isfinite(p.margin)) throw std::runtime_error("--kl-margin must be finite");
}

cv::Mat CropHistogram(const cv::Mat& bgr, const cv::Rect& box, const FailureTestParams& p) {
  const int dims = p.space == "hsv" ? 2 : 3;
  int total = 1;
  for (int i = 0; i < dims; ++i) total *= p.bins;
  cv::Mat hist = cv::Mat::zeros(1, total, CV_64F);
  const cv::Rect r = box & cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (r.area() <= 0) return hist;
  cv::Mat crop = bgr(r);
  double* h = hist.ptr<double>();
  if (p.space == "hsv") {
    cv::Mat hsv;
    cv::cvtColor(crop, hsv, cv::COLOR_BGR2HSV);  // H in 0..179, S in 0..255
    for (int y = 0; y < hsv.rows; ++y) {
      const cv::Vec3b* row = hsv.ptr<cv::Vec3b>(y);
      for (int x = 0; x < hsv.cols; ++x) {
        const int hb = row[x][0] * p.bins / 180, sb = row[x][1] * p.bins / 256;
        h[hb * p.bins + sb] += 1;
      }
    }
  } else {
    for (int y = 0; y < crop.rows; ++y) {
      const cv::Vec3b* row = crop.ptr<cv::Vec3b>(y);
      for (int x = 0; x < crop.cols; ++x) {
        const int b = row[x][0] * p.bins / 256, g = row[x][1] * p.bins / 256, rr = row[x][2] * p.bins / 256;
        h[(b * p.bins + g) * p.bins + rr] += 1;
      }
    }
  }
  return hist;
}

std::vector<cv::Rect> NeighbourBoxes(const cv::Rect& box, cv::Size frame) {
  const cv::Rect all(0, 0, frame.width, frame.height);
  std::vector<cv::Rect> out;
  for (const cv::Point& d : {cv::Point(0, -box.height), cv::Point(0, box.height), cv::Point(-box.width, 0),
                             cv::Point(box.width, 0)}) {
    const cv::Rect r = (box + d) & all;
    if (r.area() > 0) out.push_back(r);
  }
  return out;
}

cv::Mat SmoothedDistribution(const cv::Mat& counts, double epsilon) {
  cv::Mat d;
  counts.convertTo(d, CV_64F);
  const double sum = cv::sum(d)[0];
  if (sum > 0) {
    d /= sum;
  } else {
    d.setTo(1.0 / static_cast<double>(d.total()));
  }
  d += epsilon;
  d /= cv::sum(d)[0];
  return d;
}

double KlDivergence(const cv::Mat& p, const cv::Mat& q) {
  CV_Assert(p.type() == CV_64F && q.type() == CV_64F && p.total() == q.total());
  const double* a = p.ptr<double>();
  const double* b = q.ptr<double>();
  double kl = 0;
  for (size_t i = 0; i < p.total(); ++i) {
    if (a[i] > 0) kl += a[i] * std::log(a[i] / b[i]);
  }
  return kl;
}

FailureVerdict DecideFailure(const cv::Mat& positive_counts, const cv::Mat& negative_counts,
                             const cv::Mat& end_counts, const FailureTestParams& p) {
  const cv::Mat pos = SmoothedDistribution(positive_counts, p.epsilon);
  const cv::Mat neg = SmoothedDistribution(negative_counts, p.epsilon);
  const cv::Mat end = SmoothedDistribution(end_counts, p.epsilon);
  FailureVerdict v;
  v.kl_positive = KlDivergence(end, pos);
  v.kl_negative = KlDivergence(end, neg);
  v.failed = v.kl_positive > v.kl_negative + p.margin;
  return v;
}

}  // namespace trajcast::bootstrap
