// The tracking-failure test (PAPER.md, bootstrapping step 4, its formula corrected).
//
// Positives: colour histograms of the vehicle crop in the first `frames` frames of the window.
// Negatives: histograms of four crops of the same size directly above, below, left and right of
// the vehicle box in the detection frame (each clipped to the frame; a neighbour with nothing left
// after clipping is skipped). End: histograms of the vehicle crop in the last `frames` frames.
// Each group is summed and normalised to one distribution, smoothed by adding `epsilon` to every
// bin and renormalising. With d(P, Q) = sum_i P(i) log(P(i) / Q(i)) (KL divergence, nats):
//   kl_positive = d(end, positive), kl_negative = d(end, negative),
//   failed      = kl_positive > kl_negative + margin.
// That is, the track failed if what the tracker ends on looks more like the surroundings of the
// vehicle than like the vehicle itself.
//
// Histograms: "hsv" is a joint hue x saturation histogram (bins x bins; value is left out so a
// lighting change does not count as a failure); "bgr" is a joint B x G x R histogram (bins^3).
#ifndef TRAJCAST_TOOLCHAIN_BOOTSTRAP_FAILURE_TEST_H_
#define TRAJCAST_TOOLCHAIN_BOOTSTRAP_FAILURE_TEST_H_

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "toolchain/bootstrap/options.h"

namespace trajcast::bootstrap {


// Validates the parameters; throws std::runtime_error naming the bad one.
void CheckFailureTestParams(const FailureTestParams& p);

// Un-normalised histogram (counts, CV_64F, 1 x bins^k) of the crop `box` of `bgr`, clipped to the
// frame; all zeros when nothing is left after clipping.
cv::Mat CropHistogram(const cv::Mat& bgr, const cv::Rect& box, const FailureTestParams& p);

// The four neighbours (above, below, left, right) of `box`, each of its size, clipped to the
// frame; empty rectangles are left out.
std::vector<cv::Rect> NeighbourBoxes(const cv::Rect& box, cv::Size frame);

// Sum -> normalise -> + epsilon -> renormalise. An all-zero input becomes uniform.
cv::Mat SmoothedDistribution(const cv::Mat& counts, double epsilon);

// d(P, Q) = sum P log(P / Q) over bins; both must be smoothed distributions of the same size.
double KlDivergence(const cv::Mat& p, const cv::Mat& q);

struct FailureVerdict {
  double kl_positive = 0, kl_negative = 0;
  bool failed = false;
};
// From accumulated counts (sums of CropHistogram over each group).
FailureVerdict DecideFailure(const cv::Mat& positive_counts, const cv::Mat& negative_counts,
                             const cv::Mat& end_counts, const FailureTestParams& p);

}  // namespace trajcast::bootstrap

#endif  // TRAJCAST_TOOLCHAIN_BOOTSTRAP_FAILURE_TEST_H_
