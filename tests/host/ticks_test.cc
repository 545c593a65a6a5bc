#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "host/plot/plot.h"
#include "host/plot/plot_internal.h"

namespace trajcast::plot {
namespace {

// True if step is 1, 2 or 5 times a power of ten.
bool IsNiceStep(double step) {
  const double base = std::pow(10.0, std::floor(std::log10(step) + 1e-9));
  const double m = step / base;
  return std::fabs(m - 1) < 1e-9 || std::fabs(m - 2) < 1e-9 || std::fabs(m - 5) < 1e-9;
}

// The properties NiceTicks promises, for any range.
void CheckTicks(double lo, double hi, int max_ticks) {
  CAPTURE(lo);
  CAPTURE(hi);
  CAPTURE(max_ticks);
  const Ticks t = NiceTicks(lo, hi, max_ticks);
  REQUIRE(t.values.size() >= 2);
  CHECK(t.values.size() <= static_cast<size_t>(max_ticks) + 1);
  CHECK(t.step > 0);
  CHECK(IsNiceStep(t.step));
  const double tol = 1e-9 * t.step;
  CHECK(t.values.front() <= std::min(lo, hi) + tol);
  CHECK(t.values.back() >= std::max(lo, hi) - tol);
  for (size_t i = 0; i < t.values.size(); ++i) {
    const double k = t.values[i] / t.step;
    CHECK(std::fabs(k - std::round(k)) < 1e-6);  // a multiple of the step
    if (i > 0) CHECK(t.values[i] - t.values[i - 1] == doctest::Approx(t.step).epsilon(1e-9));
  }
}

TEST_SUITE("plot.ticks") {
  TEST_CASE("a range of 0 to 10 gets ticks every 2") {
    const Ticks t = NiceTicks(0, 10, 5);
    CHECK(t.step == doctest::Approx(2));
    REQUIRE(t.values.size() == 6);
    CHECK(t.values.front() == 0);
    CHECK(t.values.back() == doctest::Approx(10));
  }

  TEST_CASE("an awkward range is widened to the enclosing nice ticks") {
    const Ticks t = NiceTicks(0.13, 0.87, 8);
    CHECK(t.step == doctest::Approx(0.1));
    CHECK(t.values.front() == doctest::Approx(0.1));
    CHECK(t.values.back() == doctest::Approx(0.9));
    CheckTicks(0.13, 0.87, 8);
  }

  TEST_CASE("ticks keep their properties for tiny, huge, negative and mixed ranges") {
    CheckTicks(1e-9, 7.3e-9, 8);
    CheckTicks(3.2e-300, 9.1e-300, 6);
    CheckTicks(2e20, 9.7e21, 8);
    CheckTicks(-1e300, 1e300, 8);
    CheckTicks(-87.5, -3.25, 8);
    CheckTicks(-3.7, 12.1, 4);
    CheckTicks(99.99, 100.01, 8);
    CheckTicks(1e6, 1e6 + 1, 8);
    CheckTicks(0, 1, 1);
    CheckTicks(10, -10, 8);  // reversed input is accepted
  }

  TEST_CASE("a zero crossing gets an exact zero tick") {
    const Ticks t = NiceTicks(-0.3, 0.7, 10);
    bool has_zero = false;
    for (double v : t.values) has_zero = has_zero || v == 0.0;
    CHECK(has_zero);
  }

  TEST_CASE("a single value gets a small range around it") {
    for (double v : {0.0, 5.0, -2.5e-7, 3e12}) {
      CAPTURE(v);
      const Ticks t = NiceTicks(v, v, 8);
      REQUIRE(t.values.size() >= 2);
      CHECK(t.values.front() < v);
      CHECK(t.values.back() > v);
      CheckTicks(v, v, 8);
    }
  }

  TEST_CASE("non-finite ranges are rejected") {
    CHECK_THROWS_AS(NiceTicks(0, std::nan(""), 8), std::runtime_error);
    CHECK_THROWS_AS(NiceTicks(-INFINITY, 1, 8), std::runtime_error);
  }

  TEST_CASE("log ticks are powers of ten over many decades and 1-2-5 over few") {
    const std::vector<double> wide = LogTicks(1e-4, 1e2);
    REQUIRE(wide.size() == 7);
    for (size_t i = 0; i < wide.size(); ++i)
      CHECK(wide[i] == doctest::Approx(std::pow(10.0, -4.0 + static_cast<double>(i))));

    const std::vector<double> narrow = LogTicks(3, 250);
    const std::vector<double> expected = {5, 10, 20, 50, 100, 200};
    REQUIRE(narrow.size() == expected.size());
    for (size_t i = 0; i < expected.size(); ++i) CHECK(narrow[i] == doctest::Approx(expected[i]));

    const std::vector<double> two = LogTicks(14, 1000);  // two powers of ten: 1-2-5 added
    const std::vector<double> expected_two = {20, 50, 100, 200, 500, 1000};
    REQUIRE(two.size() == expected_two.size());
    for (size_t i = 0; i < expected_two.size(); ++i) CHECK(two[i] == doctest::Approx(expected_two[i]));

    const std::vector<double> huge = LogTicks(1e-30, 1e30);  // thinned to at most ~8 labels
    CHECK(huge.size() >= 4);
    CHECK(huge.size() <= 9);
    for (double v : huge) CHECK(v >= 1e-30 * (1 - 1e-9));
  }

  TEST_CASE("log ticks inside one factor of two fall back to linear ticks within the range") {
    const std::vector<double> t = LogTicks(3.1, 5.2);
    REQUIRE(t.size() >= 2);
    for (double v : t) {
      CHECK(v >= 3.1);
      CHECK(v <= 5.2);
    }
  }

  TEST_CASE("log ticks reject a non-positive range") {
    CHECK_THROWS_AS(LogTicks(0, 10), std::runtime_error);
    CHECK_THROWS_AS(LogTicks(-1, 10), std::runtime_error);
  }

  TEST_CASE("tick labels show the step's precision and switch to scientific when shorter") {
    CHECK(FormatTick(0.25, 0.05) == "0.25");
    CHECK(FormatTick(0.3, 0.1) == "0.3");
    CHECK(FormatTick(1500, 500) == "1500");
    CHECK(FormatTick(-3, 1) == "-3");
    CHECK(FormatTick(1e-6, 1e-6) == "1e-06");
    CHECK(FormatTick(2.5e9, 5e8) == "2.5e+09");
    CHECK(FormatTick(0.125, 0.025) == "0.125");
    CHECK(FormatTick(1e-17, 0.1) == "0");   // rounding noise around zero
    CHECK(FormatTick(-1e-17, 0.1) == "0");  // and never "-0"
  }

  TEST_CASE("the labels of one axis share one notation") {
    // One at a time, 200000 is shorter as "2e+05" and 1000000 as fixed (a tie with "1.0e+06");
    // on one axis they all take the notation with the narrower widest label.
    CHECK(FormatTick(200000, 200000) == "2e+05");
    CHECK(FormatTick(1e6, 200000) == "1000000");
    const Ticks t = NiceTicks(0, 1e6, 5);
    REQUIRE(t.step == doctest::Approx(200000));
    const std::vector<std::string> labels = internal::FormatAxisTicks(t.values, t.step, false);
    CHECK(labels == std::vector<std::string>{"0", "200000", "400000", "600000", "800000", "1000000"});
    const std::vector<std::string> tiny = internal::FormatAxisTicks({0, 5e-7, 1e-6, 1.5e-6}, 5e-7, false);
    CHECK(tiny == std::vector<std::string>{"0", "5.0e-07", "1.0e-06", "1.5e-06"});
    // Fixed notation keeps the step's decimals on zero too, so the column lines up.
    const std::vector<std::string> halves = internal::FormatAxisTicks({-0.5, 0.0, 0.5, 1.0}, 0.5, false);
    CHECK(halves == std::vector<std::string>{"-0.5", "0.0", "0.5", "1.0"});
  }
}

}  // namespace
}  // namespace trajcast::plot
