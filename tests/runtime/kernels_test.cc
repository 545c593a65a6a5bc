// Every compiled kernel path (scalar, AVX2, AVX-512, NEON: whichever this build carries and
// this CPU runs) against a straightforward double-precision implementation; the work each op
// reports comes from its prepare step (ops/), checked against a count of the valid taps.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "kernels/reference/reference.h"
#include "kernels/select.h"
#include "ops/conv1d.h"
#include "ops/dense.h"
#include "ops/folded_conv_pool.h"
#include "tests/support/model_fixtures.h"
#include "toolchain/export/fold.h"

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

// The kernel sets this build and CPU can run; the scalar one always.
std::vector<const in::KernelSet*> Sets() {
  std::vector<const in::KernelSet*> sets;
  for (auto p : {trajcast::KernelPath::kScalar, trajcast::KernelPath::kAvx2, trajcast::KernelPath::kAvx512,
                 trajcast::KernelPath::kNeon}) {
    if (const in::KernelSet* k = in::KernelSetFor(p)) sets.push_back(k);
  }
  return sets;
}

using trajcast::WeightType;
using WL = in::WeightLayout;

// The set's variant for a key (the test fails when the set lacks it).
in::KernelFn Variant(const in::KernelSet& set, in::OpKind op, WeightType w, WL layout) {
  const in::KernelEntry* e = in::FindKernel(set, op, w, layout);
  REQUIRE_MESSAGE(e != nullptr, set.name << " lacks a variant");
  return e->fn;
}
in::FoldedFn FoldedVariant(const in::KernelSet& set, WeightType w, bool blocked) {
  return Variant(set, in::OpKind::kFoldedConvPool, w, blocked ? WL::kBlocked16 : WL::kPlain).folded;
}
in::DenseFn DenseVariant(const in::KernelSet& set, WeightType w) {
  return Variant(set, in::OpKind::kDense, w, WL::kPlain).dense;
}
in::GlobalMaxPoolFn PoolVariant(const in::KernelSet& set) {
  return Variant(set, in::OpKind::kGlobalMaxPool1D, WeightType::kFloat32, WL::kPlain).global_max_pool;
}

// blocked: the weights handed to the Blocked16 Conv1D variant in WeightLayout::kBlocked16 (cout % 16 == 0).
void CheckConv(const in::KernelSet& set, uint32_t steps, uint32_t cin, uint32_t cout, uint32_t kernel, Activation act,
               bool blocked = false) {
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
  std::vector<float> packed(l.weights.size());
  for (size_t o = 0; o < cout; ++o)
    for (size_t k = 0; k < kernel; ++k)
      for (size_t i = 0; i < cin; ++i) {
        const auto layout = blocked ? trajcast::formats::WeightLayout::kBlocked16 : trajcast::formats::WeightLayout::kPlain;
        packed[trajcast::formats::ConvWeightIndex(layout, kernel, cin, o, k, i)] = l.weights[(o * kernel + k) * cin + i];
      }
  const in::Conv1DParams p{steps,
                           cin,
                           cout,
                           kernel,
                           act == Activation::kRelu ? in::Activation::kRelu : in::Activation::kLinear,
                           packed.data(),
                           l.bias.data(),
                           blocked ? in::WeightLayout::kBlocked16 : in::WeightLayout::kPlain};
  Variant(set, in::OpKind::kConv1D, WeightType::kFloat32, blocked ? WL::kBlocked16 : WL::kPlain).conv1d(p, x.data(), y.data());
  const uint64_t macs = in::PrepareConv1D(steps, cin, cout, kernel).multiply_adds;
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
  TEST_CASE("this build runs the scalar path and, on x86-64 with AVX2, the SIMD paths too") {
    const auto sets = Sets();
    REQUIRE(!sets.empty());
    CHECK(std::string(sets[0]->name) == "scalar");
    for (const in::KernelSet* k : sets) MESSAGE("kernel path tested: " << k->name);
#if defined(__x86_64__) && defined(__AVX2__)
    CHECK(sets.size() >= 2u);
#endif
  }

  TEST_CASE("conv1d with same padding matches the double reference for kernel sizes 1, 3, 5, 7 on every path") {
    for (const in::KernelSet* set : Sets()) {
      CAPTURE(set->name);
      for (uint32_t k : {1u, 3u, 5u, 7u}) {
        CAPTURE(k);
        CheckConv(*set, 25, 2, 24, k, Activation::kLinear);
        CheckConv(*set, 25, 24, 32, k, Activation::kRelu);
        CheckConv(*set, 25, 67, 37, k, Activation::kLinear);  // vector tails, odd row counts
        CheckConv(*set, 11, 128, 9, k, Activation::kRelu);
      }
    }
  }

  TEST_CASE("conv1d over weights blocked by 16 output channels matches the double reference on every path") {
    for (const in::KernelSet* set : Sets()) {
      CAPTURE(set->name);
      for (uint32_t k : {1u, 2u, 3u, 4u, 5u, 7u}) {
        CAPTURE(k);
        CheckConv(*set, 25, 2, 32, k, Activation::kRelu, true);
        CheckConv(*set, 25, 24, 64, k, Activation::kLinear, true);
        CheckConv(*set, 25, 67, 80, k, Activation::kRelu, true);  // a 4-vector group and single vectors
        CheckConv(*set, 11, 128, 16, k, Activation::kLinear, true);
        CheckConv(*set, 7, 5, 48, k, Activation::kRelu, true);  // interior shorter than a tile, or one tile
        for (uint32_t steps : {1u, 2u, 3u}) {  // shorter than the kernel
          CAPTURE(steps);
          CheckConv(*set, steps, 3, 16, k, Activation::kLinear, true);
        }
      }
    }
  }

  TEST_CASE("conv1d handles even kernels with the extra tap on the right, as PyTorch 'same', on every path") {
    for (const in::KernelSet* set : Sets()) {
      CAPTURE(set->name);
      for (uint32_t k : {2u, 4u, 6u}) {
        CAPTURE(k);
        CheckConv(*set, 9, 3, 5, k, Activation::kLinear);
        CheckConv(*set, 13, 40, 8, k, Activation::kLinear);
      }
    }
  }

  TEST_CASE("conv1d handles sequences shorter than the kernel on every path") {
    for (const in::KernelSet* set : Sets()) {
      CAPTURE(set->name);
      for (uint32_t steps : {1u, 2u, 3u}) {
        for (uint32_t k : {5u, 7u}) {
          CAPTURE(steps);
          CAPTURE(k);
          CheckConv(*set, steps, 2, 4, k, Activation::kRelu);
          CheckConv(*set, steps, 33, 5, k, Activation::kLinear);
        }
      }
    }
  }

  TEST_CASE("conv1d with kernel 3 on a hand-made case gives the hand-computed values") {
    // One input channel [1, 2, 3], one output, weights [1, 10, 100], bias 0.5:
    // y[0] = 10*1 + 100*2 + 0.5, y[1] = 1 + 20 + 300 + 0.5, y[2] = 2 + 30 + 0.5.
    const float w[] = {1, 10, 100}, b[] = {0.5f}, x[] = {1, 2, 3};
    float y[3];
    ref::Conv1D(in::Conv1DParams{3, 1, 1, 3, in::Activation::kLinear, w, b, in::WeightLayout::kPlain}, x, y);
    CHECK(in::PrepareConv1D(3, 1, 1, 3).multiply_adds == 7u);  // 2 + 3 + 2 taps
    CHECK(y[0] == doctest::Approx(210.5));
    CHECK(y[1] == doctest::Approx(321.5));
    CHECK(y[2] == doctest::Approx(32.5));
  }

  TEST_CASE("dense matches the double reference, with and without ReLU, batched, on every path") {
    for (const in::KernelSet* set : Sets()) {
    CAPTURE(set->name);
    for (Activation act : {Activation::kLinear, Activation::kRelu}) {
      LayerSpec l;
      l.kind = LayerKind::kDense;
      l.in = 1024;
      l.out = 256;
      l.activation = act;
      l.weights = RandomVector(size_t{l.in} * l.out, 3);
      l.bias = RandomVector(l.out, 4);
      // 7 vehicles (a block of 4 and 3 single ones), input stride wider than the input.
      const uint32_t batch = 7;
      const size_t stride = l.in + 16;
      const std::vector<float> x = RandomVector(batch * stride, 5);
      std::vector<float> y(batch * size_t{l.out + 3}, -999.0f);
      const in::DenseParams p{l.in, l.out, act == Activation::kRelu ? in::Activation::kRelu : in::Activation::kLinear,
                              l.weights.data(), l.bias.data(), nullptr};
      DenseVariant(*set, WeightType::kFloat32)(p, batch, x.data(), stride, y.data(), l.out + 3);
      double worst = 0;
      int zeros = 0;
      for (uint32_t b = 0; b < batch; ++b) {
        const auto expect = trajcast::testing::RefDense(
            l, std::vector<double>(x.begin() + long(b * stride), x.begin() + long(b * stride + l.in)));
        std::vector<float> single(l.out);
        DenseVariant(*set, WeightType::kFloat32)(p, 1, x.data() + b * stride, stride, single.data(), l.out);
        for (size_t i = 0; i < l.out; ++i) {
          const float got = y[b * (l.out + 3) + i];
          worst = std::max(worst, std::abs(double(got) - expect[i]));
          zeros += got == 0.0f;
          CHECK(got == single[i]);  // a vehicle's result does not depend on the batch
        }
      }
      CHECK(worst <= kTol * l.in);
      CHECK(in::PrepareDense(l.in, l.out).multiply_adds == uint64_t{l.in} * l.out);
      if (act == Activation::kRelu) CHECK(zeros > 0);
    }
    }
  }

  TEST_CASE("dense over binary16 weights (schema 1.5) matches the double formula of those halves, batched, on every path") {
    // 1027 inputs (whole vectors and a scalar tail), 50 outputs (blocks of 4 rows and 2 single
    // rows, the folded paper model's head), 6 vehicles (a block of 4 and 2 single ones).
    LayerSpec l;
    l.kind = LayerKind::kDense;
    l.in = 1027;
    l.out = 50;
    l.weight_type = trajcast::formats::WeightType::kFloat16;
    const std::vector<float> w = RandomVector(size_t{l.in} * l.out, 31);
    for (float v : w) l.weights_f16.push_back(trajcast::exporter::FloatToHalf(v));
    l.bias = RandomVector(l.out, 32);
    const uint32_t batch = 6;
    const size_t stride = l.in + 5;
    const std::vector<float> x = RandomVector(batch * stride, 33);
    for (const in::KernelSet* set : Sets()) {
      CAPTURE(set->name);
      for (Activation act : {Activation::kLinear, Activation::kRelu}) {
        l.activation = act;
        const in::DenseParams p{l.in, l.out, act == Activation::kRelu ? in::Activation::kRelu : in::Activation::kLinear,
                                nullptr, l.bias.data(), l.weights_f16.data()};
        std::vector<float> y(batch * size_t{l.out}, -999.0f);
        DenseVariant(*set, WeightType::kFloat16)(p, batch, x.data(), stride, y.data(), l.out);
        double worst = 0;
        for (uint32_t b = 0; b < batch; ++b) {
          const auto expect = trajcast::testing::RefDense(
              l, std::vector<double>(x.begin() + long(b * stride), x.begin() + long(b * stride + l.in)));
          std::vector<float> single(l.out);
          DenseVariant(*set, WeightType::kFloat16)(p, 1, x.data() + b * stride, stride, single.data(), l.out);
          for (size_t i = 0; i < l.out; ++i) {
            worst = std::max(worst, std::abs(double(y[b * l.out + i]) - expect[i]));
            CHECK(y[b * l.out + i] == single[i]);  // a vehicle's result does not depend on the batch
          }
        }
        CHECK(worst <= kTol * l.in);  // float accumulation only: the halves are the weights
      }
    }
  }

  TEST_CASE("global max pool takes the maximum over time per channel") {
    const float x[] = {1, -5, 3,   //
                       4, -6, 3,   //
                       2, -1, 3};  // [3 steps][3 channels]
    for (const in::KernelSet* set : Sets()) {
      CAPTURE(set->name);
      float y[3];
      PoolVariant(*set)({3, 3}, x, y);
      CHECK(y[0] == 4);
      CHECK(y[1] == -1);
      CHECK(y[2] == 3);
      float single[3];
      PoolVariant(*set)({1, 3}, x, single);
      CHECK(single[1] == -5);
      // Wide enough for whole vectors plus a tail.
      const std::vector<float> big = RandomVector(25 * 37, 9);
      std::vector<float> m(37);
      PoolVariant(*set)({25, 37}, big.data(), m.data());
      for (size_t c = 0; c < 37; ++c) {
        float e = big[c];
        for (size_t t = 1; t < 25; ++t) e = std::max(e, big[t * 37 + c]);
        CHECK(m[c] == e);
      }
    }
  }

  TEST_CASE("the folded op matches its double formula for fp32, fp16 and int8 weights, plain and blocked, on every path") {
    // steps 11, window 5 (2 left), 3 distinct kernels, 2 input channels. Plain: 83 output channels
    // (4-vector blocks, single vectors and a scalar tail); blocked by 16: 80 (4-vector blocks and
    // single vectors on every set, 16-channel blocks straddling a 64-channel reference block).
    const uint32_t steps = 11, window = 5, left = 2, cin = 2, nk = 3;
    std::vector<uint32_t> kos(steps, 1);
    kos[0] = 0;
    kos[1] = 2;
    kos[steps - 1] = 2;
    const uint32_t batch = 5;  // four vehicles at once, then one alone
    const size_t stride = steps * cin + 4;
    const std::vector<float> x = RandomVector(batch * stride, 23);
    for (const auto layout : {trajcast::formats::WeightLayout::kPlain, trajcast::formats::WeightLayout::kBlocked16}) {
      const bool blocked = layout == trajcast::formats::WeightLayout::kBlocked16;
      CAPTURE(blocked);
      const uint32_t cout = blocked ? 80 : 83;
      // w, w16f: plain order, what the check reads; stored32, stored16: the kernels' layout.
      const std::vector<float> w = RandomVector(size_t{nk} * window * cin * cout, 21);
      const std::vector<float> bias = RandomVector(size_t{nk} * cout, 22);
      std::vector<uint16_t> w16(w.size());
      std::vector<float> w16f(w.size());
      for (size_t i = 0; i < w.size(); ++i) {
        // binary16 of w[i], truncated toward zero (any half will do: the check uses its exact value)
        uint32_t bits;
        std::memcpy(&bits, &w[i], 4);
        const uint32_t exp = (bits >> 23) & 0xffu;
        w16[i] = exp < 113 ? uint16_t((bits >> 16) & 0x8000u)
                           : uint16_t(((bits >> 16) & 0x8000u) | ((exp - 112u) << 10) | ((bits >> 13) & 0x3ffu));
        w16f[i] = in::HalfToFloat(w16[i]);
      }
      // int8: q in [-127, 127] from w, one positive scale per (kernel, channel); the check reads
      // q * scale exactly as the schema defines it (bias + scale * sum q x).
      const std::vector<float> scale_noise = RandomVector(size_t{nk} * cout, 24);
      std::vector<float> scales(scale_noise.size());
      for (size_t i = 0; i < scales.size(); ++i) scales[i] = 0.01f + 0.005f * std::abs(scale_noise[i]);
      std::vector<int8_t> q(w.size());
      for (size_t i = 0; i < w.size(); ++i) q[i] = int8_t(std::clamp(std::lround(w[i] * 60.0f), -127L, 127L));
      std::vector<float> stored32(w.size());
      std::vector<uint16_t> stored16(w.size());
      std::vector<int8_t> stored8(w.size());
      for (size_t k = 0; k < nk; ++k)
        for (size_t d = 0; d < window; ++d)
          for (size_t i = 0; i < cin; ++i)
            for (size_t c = 0; c < cout; ++c) {
              const size_t from = ((k * window + d) * cin + i) * cout + c;
              const size_t to = trajcast::formats::FoldedWeightIndex(layout, nk, window, cin, cout, k, d, i, c);
              stored32[to] = w[from];
              stored16[to] = w16[from];
              stored8[to] = q[from];
            }
      if (blocked) CHECK(stored32 != w);  // the layouts differ
      for (const in::KernelSet* set : Sets()) {
        CAPTURE(set->name);
        for (int precision : {32, 16, 8}) {
          CAPTURE(precision);
          const bool half = precision == 16, int8 = precision == 8;
          const std::vector<float>& wf = half ? w16f : w;
          const in::FoldedParams p{steps,
                                   cin,
                                   cout,
                                   window,
                                   left,
                                   kos.data(),
                                   precision == 32 ? stored32.data() : nullptr,
                                   half ? stored16.data() : nullptr,
                                   int8 ? stored8.data() : nullptr,
                                   int8 ? scales.data() : nullptr,
                                   bias.data(),
                                   nk,
                                   blocked ? in::WeightLayout::kBlocked16 : in::WeightLayout::kPlain};
          const WeightType wt = int8 ? WeightType::kInt8 : half ? WeightType::kFloat16 : WeightType::kFloat32;
          const in::FoldedFn fn = FoldedVariant(*set, wt, blocked);
          std::vector<float> y(batch * size_t{cout}, -999.0f);
          fn(p, batch, x.data(), stride, y.data(), cout);
          // One vehicle alone gives the same bits as inside the batch (the determinism rule).
          std::vector<float> y1(cout, -999.0f);
          fn(p, 1, x.data() + stride, stride, y1.data(), cout);
          CHECK(std::memcmp(y1.data(), y.data() + cout, cout * sizeof(float)) == 0);
          double worst = 0;
          for (uint32_t b = 0; b < batch; ++b) {
            for (uint32_t c = 0; c < cout; ++c) {
              double m = -1e300;
              for (int64_t t = 0; t < steps; ++t) {
                const uint32_t k = kos[size_t(t)];
                double acc = 0;
                for (int64_t d = 0; d < window; ++d) {
                  const int64_t u = t - left + d;
                  if (u < 0 || u >= steps) continue;
                  for (uint32_t i = 0; i < cin; ++i) {
                    const size_t at = ((k * window + size_t(d)) * cin + i) * cout + c;
                    acc += (int8 ? double(q[at]) : double(wf[at])) * x[b * stride + size_t(u) * cin + i];
                  }
                }
                m = std::max(m, bias[k * cout + c] + (int8 ? double(scales[k * cout + c]) * acc : acc));
              }
              worst = std::max(worst, std::abs(m - y[b * cout + c]));
            }
          }
          CHECK(worst < 1e-5);
        }
      }
    }
    CHECK(in::PrepareFolded(steps, cin, 83, window, left).multiply_adds == in::ValidTaps(steps, window, left) * cin * 83);
    CHECK(in::ValidTaps(11, 5, 2) == 11u * 5 - 6);  // 3 taps missing at each end
  }

  TEST_CASE("the folded op groups positions (edge pairs, interior runs) without changing a bit, on every path") {
    // Shapes that take each branch of the SIMD schedule: edges that pair up (window 5, 2 left),
    // edges that do not (window 4, 1 left: 1 cut at the start, 2 at the end), no whole window at
    // all (3 steps, window 7), every window whole (window 1), interior runs broken by a change of
    // kernel, and 3 input channels (the generic inner loop). Each against the double formula, and
    // a vehicle alone against the same vehicle inside batches of 2 and 3, plain against blocked.
    struct Shape {
      uint32_t steps, window, left, cin;
      std::vector<uint32_t> kos;
    };
    const std::vector<Shape> shapes = {
        {11, 5, 2, 2, {0, 2, 1, 1, 1, 1, 1, 1, 1, 3, 4}},
        {12, 4, 1, 2, {0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 2, 3}},
        {3, 7, 3, 2, {0, 1, 2}},
        {6, 1, 0, 2, {0, 0, 0, 0, 0, 0}},
        {20, 5, 2, 2, {0, 1, 2, 2, 2, 3, 3, 2, 2, 2, 2, 2, 3, 2, 2, 2, 2, 2, 1, 0}},
        {11, 5, 2, 3, {0, 1, 2, 2, 2, 2, 2, 2, 2, 1, 0}},
    };
    const uint32_t cout = 80, nk = 5;
    for (const Shape& sh : shapes) {
      CAPTURE(sh.steps);
      CAPTURE(sh.window);
      CAPTURE(sh.cin);
      const size_t stride = size_t{sh.steps} * sh.cin + 3;
      const std::vector<float> x = RandomVector(6 * stride, 31 + sh.steps);  // 6 vehicles: a four and a pair
      const std::vector<float> w = RandomVector(size_t{nk} * sh.window * sh.cin * cout, 32 + sh.window);
      const std::vector<float> bias = RandomVector(size_t{nk} * cout, 33);
      // Plain [k][d][i][c] -> Blocked16, for the fp32 weights and the int8 ones.
      auto to_blocked = [&](const auto& plain) {
        std::decay_t<decltype(plain)> out(plain.size());
        for (size_t k = 0; k < nk; ++k)
          for (size_t d = 0; d < sh.window; ++d)
            for (size_t i = 0; i < sh.cin; ++i)
              for (size_t c = 0; c < cout; ++c)
                out[trajcast::formats::FoldedWeightIndex(trajcast::formats::WeightLayout::kBlocked16, nk, sh.window,
                                                         sh.cin, cout, k, d, i, c)] =
                    plain[((k * sh.window + d) * sh.cin + i) * cout + c];
        return out;
      };
      const std::vector<float> blocked = to_blocked(w);
      // The int8 run: q = w * 50 rounded, scale 0.02 for every (kernel, channel), so q * scale ~ w.
      std::vector<int8_t> q(w.size());
      for (size_t j = 0; j < w.size(); ++j) q[j] = int8_t(std::clamp(std::lround(w[j] * 50.0f), -127L, 127L));
      const std::vector<int8_t> q_blocked = to_blocked(q);
      const std::vector<float> scales(size_t{nk} * cout, 0.02f);
      for (const in::KernelSet* set : Sets()) {
        for (const bool int8 : {false, true}) {
          CAPTURE(set->name);
          CAPTURE(int8);
          in::FoldedParams plain{sh.steps, sh.cin,      cout, sh.window, sh.left, sh.kos.data(),
                                 w.data(), nullptr,     nullptr, nullptr, bias.data(), nk, in::WeightLayout::kPlain};
          in::FoldedParams blk = plain;
          blk.kernels = blocked.data();
          blk.layout = in::WeightLayout::kBlocked16;
          if (int8) {
            plain.kernels = blk.kernels = nullptr;
            plain.kernels_i8 = q.data();
            blk.kernels_i8 = q_blocked.data();
            plain.scales = blk.scales = scales.data();
          }
          const WeightType wt = int8 ? WeightType::kInt8 : WeightType::kFloat32;
          const in::FoldedFn fn = FoldedVariant(*set, wt, false);
          const in::FoldedFn fn_blocked = FoldedVariant(*set, wt, true);
          std::vector<float> y3(3 * size_t{cout}), y2(2 * size_t{cout}), y1(cout), yb(3 * size_t{cout});
          fn(plain, 3, x.data(), stride, y3.data(), cout);
          fn(plain, 2, x.data() + stride, stride, y2.data(), cout);
          fn(plain, 1, x.data() + 2 * stride, stride, y1.data(), cout);
          fn_blocked(blk, 3, x.data(), stride, yb.data(), cout);
          CHECK(std::memcmp(y3.data(), yb.data(), y3.size() * sizeof(float)) == 0);
          CHECK(std::memcmp(y3.data() + cout, y2.data(), cout * sizeof(float)) == 0);
          CHECK(std::memcmp(y3.data() + 2 * cout, y2.data() + cout, cout * sizeof(float)) == 0);
          CHECK(std::memcmp(y3.data() + 2 * cout, y1.data(), cout * sizeof(float)) == 0);
          // A batch of 6 (four vehicles at once, then a pair): each vehicle as alone.
          std::vector<float> y6(6 * size_t{cout}), alone(cout);
          fn(plain, 6, x.data(), stride, y6.data(), cout);
          for (uint32_t b = 0; b < 6; ++b) {
            fn(plain, 1, x.data() + b * stride, stride, alone.data(), cout);
            CHECK(std::memcmp(y6.data() + b * cout, alone.data(), cout * sizeof(float)) == 0);
          }
          fn_blocked(blk, 6, x.data(), stride, y6.data(), cout);
          CHECK(std::memcmp(y6.data(), y3.data(), 3 * cout * sizeof(float)) == 0);
          double worst = 0;
          for (uint32_t b = 0; b < 3; ++b) {
            for (uint32_t c = 0; c < cout; ++c) {
              double m = -1e300;
              for (int64_t t = 0; t < sh.steps; ++t) {
                const uint32_t k = sh.kos[size_t(t)];
                double acc = 0;
                for (int64_t d = 0; d < sh.window; ++d) {
                  const int64_t u = t - sh.left + d;
                  if (u < 0 || u >= sh.steps) continue;
                  for (uint32_t i = 0; i < sh.cin; ++i) {
                    const size_t at = ((k * sh.window + size_t(d)) * sh.cin + i) * cout + c;
                    acc += (int8 ? double(q[at]) : double(w[at])) * x[b * stride + size_t(u) * sh.cin + i];
                  }
                }
                m = std::max(m, bias[k * cout + c] + (int8 ? double(scales[k * cout + c]) * acc : acc));
              }
              worst = std::max(worst, std::abs(m - y3[b * cout + c]));
            }
          }
          CHECK(worst < kTol);
        }
      }
    }
  }

  TEST_CASE("binary16 bits convert to the float they denote") {
    CHECK(in::HalfToFloat(0x3c00) == 1.0f);
    CHECK(in::HalfToFloat(0xc000) == -2.0f);
    CHECK(in::HalfToFloat(0x7bff) == 65504.0f);
    CHECK(in::HalfToFloat(0x0001) == std::ldexp(1.0f, -24));  // smallest subnormal
    CHECK(in::HalfToFloat(0x0200) == std::ldexp(1.0f, -15));
    CHECK(in::HalfToFloat(0x8000) == 0.0f);
    CHECK(std::isinf(in::HalfToFloat(0x7c00)));
    // Every finite half, against its value computed in double (on Arm the FPU converts).
    size_t wrong = 0;
    for (uint32_t h = 0; h <= 0xffff; ++h) {
      if ((h & 0x7c00u) == 0x7c00u) continue;  // infinities and NaNs
      const float got = in::HalfToFloat(static_cast<uint16_t>(h));
      const double expect = trajcast::testing::HalfToDouble(static_cast<uint16_t>(h));
      wrong += double(got) != expect || std::signbit(got) != bool(h & 0x8000u);
    }
    CHECK(wrong == 0);
  }
}
