#include <doctest/doctest.h>

#include <opencv2/core.hpp>

#include <cmath>

#include "toolchain/bootstrap/failure_test.h"

namespace tb = trajcast::bootstrap;

namespace {
cv::Mat Row(std::initializer_list<double> v) {
  cv::Mat m(1, static_cast<int>(v.size()), CV_64F);
  int i = 0;
  for (double x : v) m.at<double>(0, i++) = x;
  return m;
}
}  // namespace

TEST_SUITE("bootstrap.failure_test") {
  TEST_CASE("KL divergence is zero for equal distributions and matches a hand computation") {
    const cv::Mat p = Row({0.5, 0.5}), q = Row({0.9, 0.1});
    CHECK(tb::KlDivergence(p, p) == doctest::Approx(0));
    CHECK(tb::KlDivergence(p, q) == doctest::Approx(0.5 * std::log(0.5 / 0.9) + 0.5 * std::log(0.5 / 0.1)));
    // d(P, Q) is not symmetric: the end crops are the first argument.
    CHECK(tb::KlDivergence(q, p) != doctest::Approx(tb::KlDivergence(p, q)));
  }

  TEST_CASE("smoothing makes every bin positive and the distribution sum to one") {
    const cv::Mat d = tb::SmoothedDistribution(Row({3, 0, 1, 0}), 0.01);
    CHECK(cv::sum(d)[0] == doctest::Approx(1));
    CHECK(d.at<double>(0, 1) > 0);
    CHECK(d.at<double>(0, 0) == doctest::Approx((0.75 + 0.01) / 1.04));
    const cv::Mat u = tb::SmoothedDistribution(Row({0, 0}), 0.01);
    CHECK(u.at<double>(0, 0) == doctest::Approx(0.5));
  }

  TEST_CASE("a track whose end looks like its negatives fails, one whose end looks like its positives does not") {
    tb::FailureTestParams p;
    const cv::Mat pos = Row({90, 10, 0, 0}), neg = Row({0, 5, 45, 50});
    tb::FailureVerdict v = tb::DecideFailure(pos, neg, Row({80, 15, 5, 0}), p);
    CHECK_FALSE(v.failed);
    CHECK(v.kl_positive < v.kl_negative);
    v = tb::DecideFailure(pos, neg, Row({2, 8, 40, 50}), p);
    CHECK(v.failed);
    CHECK(v.kl_positive > v.kl_negative);
    // A margin larger than the gap turns the verdict back.
    p.margin = v.kl_positive - v.kl_negative + 0.01;
    CHECK_FALSE(tb::DecideFailure(pos, neg, Row({2, 8, 40, 50}), p).failed);
  }

  TEST_CASE("crop histograms count the pixels of the clipped crop in the right bin") {
    cv::Mat img(20, 20, CV_8UC3, cv::Scalar(0, 0, 255));  // pure red, BGR
    tb::FailureTestParams p;
    p.bins = 4;
    cv::Mat h = tb::CropHistogram(img, cv::Rect(15, 15, 10, 10), p);  // 5x5 left after clipping
    CHECK(h.total() == 16u);
    CHECK(cv::sum(h)[0] == doctest::Approx(25));
    CHECK(h.at<double>(0, 0 * 4 + 3) == doctest::Approx(25));  // hue 0, saturation 255
    p.space = "bgr";
    h = tb::CropHistogram(img, cv::Rect(0, 0, 4, 4), p);
    CHECK(h.total() == 64u);
    CHECK(h.at<double>(0, (0 * 4 + 0) * 4 + 3) == doctest::Approx(16));
    CHECK(cv::sum(tb::CropHistogram(img, cv::Rect(30, 30, 5, 5), p))[0] == doctest::Approx(0));
  }

  TEST_CASE("neighbour crops are the four same-size boxes around the vehicle, clipped to the frame") {
    auto n = tb::NeighbourBoxes(cv::Rect(40, 30, 20, 10), cv::Size(100, 100));
    REQUIRE(n.size() == 4);
    CHECK(n[0] == cv::Rect(40, 20, 20, 10));  // above
    CHECK(n[1] == cv::Rect(40, 40, 20, 10));  // below
    CHECK(n[2] == cv::Rect(20, 30, 20, 10));  // left
    CHECK(n[3] == cv::Rect(60, 30, 20, 10));  // right
    n = tb::NeighbourBoxes(cv::Rect(0, 0, 20, 10), cv::Size(30, 100));
    REQUIRE(n.size() == 2);  // nothing above or left
    CHECK(n[0] == cv::Rect(0, 10, 20, 10));
    CHECK(n[1] == cv::Rect(20, 0, 10, 10));  // clipped on the right
  }

  TEST_CASE("bad failure-test parameters are refused") {
    tb::FailureTestParams p;
    p.space = "lab";
    CHECK_THROWS_AS(tb::CheckFailureTestParams(p), std::runtime_error);
    p = {};
    p.frames = 0;
    CHECK_THROWS_AS(tb::CheckFailureTestParams(p), std::runtime_error);
    p = {};
    p.epsilon = 0;
    CHECK_THROWS_AS(tb::CheckFailureTestParams(p), std::runtime_error);
    CHECK_NOTHROW(tb::CheckFailureTestParams({}));
  }
}
