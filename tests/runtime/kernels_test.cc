// Reference kernels against a straightforward double-precision implementation.
#include <doctest/doctest.h>

#include <random>
#include <vector>

#include "kernels/reference/reference.h"
#include "tests/support/model_fixtures.h"

namespace {

using trajcast::formats::Activation;
using trajcast::formats::LayerKind;
using trajcast::formats::LayerSpec;
namespace ref = trajcast::internal::reference;
namespace in = trajcast::internal;

std::vector<float> RandomVector(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> v(n);
  for (float& x : v) x = u(rng);
  return v;
}

// Tolerance: float accumulation of n products of values in [-1, 1] against double.
constexpr double kTol = 1e-5;

void CheckConv(uint32_t steps, uint32_t cin, uint32_t cout, uint32_t kernel, Activation act) {
  LayerSpec l;
  l.kind = LayerKind::kConv1D;
  l.in = cin;
  l.out = cout;
  l.kernel_size = kernel;
  l.activation = act;
  l.weights = RandomVector(size_t{cout} * kernel * cin, 11 + kernel);
  l.bias = RandomVector(cout, 12 + kernel);
  const std::vector<float> x = RandomVector(size_t{steps} * cin, 13 + steps);
  const std::vector<double> xd(x.begin(), x.end());
  const std::vector<double> expect = trajcast::testing::RefConv1D(l, xd, steps);
  std::vector<float> y(size_t{steps} * cout, -999.0f);
  const in::Conv1DParams p{steps, cin, cout, kernel,
                           act == Activation::kRelu ? in::Activation::kRelu : in::Activation::kLinear,
                           l.weights.data(), l.bias.data()};
  const uint64_t macs = ref::Conv1D(p, x.data(), y.data());
  double worst = 0;
  for (size_t i = 0; i < y.size(); ++i) worst = std::max(worst, std::abs(double(y[i]) - expect[i]));
  CHECK(worst <= kTol * kernel * cin);
  // Multiply-adds: every (t, k) pair that lands inside the sequence, times cin * cout.
  uint64_t valid_taps = 0;
  const long pad = (long(kernel) - 1) / 2;
  for (long t = 0; t < long(steps); ++t)
    for (long k = 0; k < long(kernel); ++k) valid_taps += (t + k - pad >= 0 && t + k - pad < long(steps)) ? 1 : 0;
  CHECK(macs == valid_taps * cin * cout);
}

}  // namespace

TEST_SUITE("runtime.kernels") {
  TEST_CASE("conv1d with same padding matches the double reference for kernel sizes 1, 3, 5, 7") {
    for (uint32_t k : {1u, 3u, 5u, 7u}) {
      CAPTURE(k);
      CheckConv(25, 2, 24, k, Activation::kLinear);
      CheckConv(25, 24, 32, k, Activation::kRelu);
    }
  }

  TEST_CASE("conv1d handles even kernels with the extra tap on the right, as PyTorch 'same'") {
    for (uint32_t k : {2u, 4u, 6u}) {
      CAPTURE(k);
      CheckConv(9, 3, 5, k, Activation::kLinear);
    }
  }

  TEST_CASE("conv1d handles sequences shorter than the kernel") {
    for (uint32_t steps : {1u, 2u, 3u}) {
      for (uint32_t k : {5u, 7u}) {
        CAPTURE(steps);
        CAPTURE(k);
        CheckConv(steps, 2, 4, k, Activation::kRelu);
      }
    }
  }

  TEST_CASE("conv1d with kernel 3 on a hand-made case gives the hand-computed values") {
    // One input channel [1, 2, 3], one output, weights [1, 10, 100], bias 0.5:
    // y[0] = 10*1 + 100*2 + 0.5, y[1] = 1 + 20 + 300 + 0.5, y[2] = 2 + 30 + 0.5.
    const float w[] = {1, 10, 100}, b[] = {0.5f}, x[] = {1, 2, 3};
    float y[3];
    ref::Conv1D(in::Conv1DParams{3, 1, 1, 3, in::Activation::kLinear, w, b}, x, y);
    CHECK(y[0] == doctest::Approx(210.5));
    CHECK(y[1] == doctest::Approx(321.5));
    CHECK(y[2] == doctest::Approx(32.5));
  }

  TEST_CASE("dense matches the double reference, with and without ReLU") {
    for (Activation act : {Activation::kLinear, Activation::kRelu}) {
      LayerSpec l;
      l.kind = LayerKind::kDense;
      l.in = 1024;
      l.out = 256;
      l.activation = act;
      l.weights = RandomVector(size_t{l.in} * l.out, 3);
      l.bias = RandomVector(l.out, 4);
      const std::vector<float> x = RandomVector(l.in, 5);
      const auto expect = trajcast::testing::RefDense(l, std::vector<double>(x.begin(), x.end()));
      std::vector<float> y(l.out);
      const uint64_t macs = ref::Dense(
          in::DenseParams{l.in, l.out, act == Activation::kRelu ? in::Activation::kRelu : in::Activation::kLinear,
                          l.weights.data(), l.bias.data()},
          x.data(), y.data());
      double worst = 0;
      int zeros = 0;
      for (size_t i = 0; i < y.size(); ++i) {
        worst = std::max(worst, std::abs(double(y[i]) - expect[i]));
        zeros += y[i] == 0.0f;
      }
      CHECK(worst <= kTol * l.in);
      CHECK(macs == uint64_t{l.in} * l.out);
      if (act == Activation::kRelu) CHECK(zeros > 0);
    }
  }

  TEST_CASE("global max pool takes the maximum over time per channel") {
    const float x[] = {1, -5, 3,   //
                       4, -6, 3,   //
                       2, -1, 3};  // [3 steps][3 channels]
    float y[3];
    ref::GlobalMaxPool(3, 3, x, y);
    CHECK(y[0] == 4);
    CHECK(y[1] == -1);
    CHECK(y[2] == 3);
    float single[3];
    ref::GlobalMaxPool(1, 3, x, single);
    CHECK(single[1] == -5);
  }
}
