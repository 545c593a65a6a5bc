// The folded op (FoldedConvPool) on every compiled kernel path against its double formula
// (kernels.h), for fp32, fp16 and int8 weights in both layouts, and the bit-identity rules of its
// SIMD schedule: a vehicle alone equals the same vehicle in any batch, plain equals blocked.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <type_traits>
#include <vector>

#include "ops/folded_conv_pool.h"
#include "tests/runtime/kernel_sets.h"
#include "toolchain/export/fold.h"

namespace {

namespace in = trajcast::internal;
using namespace trajcast::testing::kernels;  // NOLINT: the suite's helpers
using trajcast::formats::FoldedWeightIndex;
using FL = trajcast::formats::WeightLayout;

// The geometry of one folded op: positions, window, input and output channels, kernels.
struct Geometry {
  uint32_t steps, window, left, cin, cout, nk;
  const uint32_t* kos;
  size_t count() const { return size_t{nk} * window * cin * cout; }
};

// Plain [k][d][i][c] weights in `layout`'s order.
template <typename T>
std::vector<T> InLayout(const Geometry& g, FL layout, const std::vector<T>& plain) {
  std::vector<T> out(plain.size());
  for (size_t k = 0; k < g.nk; ++k)
    for (size_t d = 0; d < g.window; ++d)
      for (size_t i = 0; i < g.cin; ++i)
        for (size_t c = 0; c < g.cout; ++c)
          out[FoldedWeightIndex(layout, g.nk, g.window, g.cin, g.cout, k, d, i, c)] =
              plain[((k * g.window + d) * g.cin + i) * g.cout + c];
  return out;
}

// The worst error of y ([batch][cout]) against the double formula over plain weights: w as the
// floats the kernel must use, or (q != null) int8 q with per-(kernel, channel) scales.
double WorstError(const Geometry& g, const float* w, const int8_t* q, const float* scales, const float* bias,
                  const float* x, size_t stride, const float* y, uint32_t batch) {
  double worst = 0;
  for (uint32_t b = 0; b < batch; ++b) {
    for (uint32_t c = 0; c < g.cout; ++c) {
      double m = -1e300;
      for (int64_t t = 0; t < g.steps; ++t) {
        const uint32_t k = g.kos[size_t(t)];
        double acc = 0;
        for (int64_t d = 0; d < g.window; ++d) {
          const int64_t u = t - g.left + d;
          if (u < 0 || u >= g.steps) continue;
          for (uint32_t i = 0; i < g.cin; ++i) {
            const size_t at = ((k * g.window + size_t(d)) * g.cin + i) * g.cout + c;
            acc += (q ? double(q[at]) : double(w[at])) * x[b * stride + size_t(u) * g.cin + i];
          }
        }
        m = std::max(m, bias[k * g.cout + c] + (q ? double(scales[k * g.cout + c]) * acc : acc));
      }
      worst = std::max(worst, std::abs(m - y[b * g.cout + c]));
    }
  }
  return worst;
}

// Random weights of one geometry in every stored form: fp32, binary16 (truncated toward zero: any
// half will do, the check uses its exact value) and int8 with positive per-channel scales, plain
// (what the check reads) and in the kernels' layout.
struct Weights {
  std::vector<float> w, bias, w16f, scales;
  std::vector<uint16_t> w16;
  std::vector<int8_t> q;
  std::vector<float> stored32;
  std::vector<uint16_t> stored16;
  std::vector<int8_t> stored8;
  Weights(const Geometry& g, FL layout)
      : w(RandomVector(g.count(), 21)), bias(RandomVector(size_t{g.nk} * g.cout, 22)), w16f(w.size()),
        scales(size_t{g.nk} * g.cout), w16(w.size()), q(w.size()) {
    for (size_t i = 0; i < w.size(); ++i) {
      uint32_t bits;
      std::memcpy(&bits, &w[i], 4);
      const uint32_t exp = (bits >> 23) & 0xffu;
      w16[i] = exp < 113 ? uint16_t((bits >> 16) & 0x8000u)
                         : uint16_t(((bits >> 16) & 0x8000u) | ((exp - 112u) << 10) | ((bits >> 13) & 0x3ffu));
      w16f[i] = in::HalfToFloat(w16[i]);
      q[i] = int8_t(std::clamp(std::lround(w[i] * 60.0f), -127L, 127L));
    }
    const std::vector<float> noise = RandomVector(scales.size(), 24);
    for (size_t i = 0; i < scales.size(); ++i) scales[i] = 0.01f + 0.005f * std::abs(noise[i]);
    stored32 = InLayout(g, layout, w);
    stored16 = InLayout(g, layout, w16);
    stored8 = InLayout(g, layout, q);
  }
  // The op's params for one stored precision (32, 16 or 8 bits).
  in::FoldedParams Params(const Geometry& g, int precision, bool blocked) const {
    return in::FoldedParams{g.steps, g.cin, g.cout, g.window, g.left, g.kos,
                            precision == 32 ? stored32.data() : nullptr,
                            precision == 16 ? stored16.data() : nullptr,
                            precision == 8 ? stored8.data() : nullptr,
                            precision == 8 ? scales.data() : nullptr,
                            bias.data(), g.nk, blocked ? in::WeightLayout::kBlocked16 : in::WeightLayout::kPlain,
                            nullptr, nullptr};
  }
};

WeightType TypeOf(int precision) {
  return precision == 8 ? WeightType::kInt8 : precision == 16 ? WeightType::kFloat16 : WeightType::kFloat32;
}

// A shape that takes one branch of the SIMD schedule (edge pairs, cut edges, no whole window,
// every window whole, interior runs broken by a change of kernel, the generic input loop).
struct Shape {
  uint32_t steps, window, left, cin;
  std::vector<uint32_t> kos;
};

// Each vehicle alone against the same vehicle inside batches of 2, 3 and 6 (four vehicles at
// once, then a pair), plain against blocked; returns the batch of 3 for the formula check.
std::vector<float> CheckBatchesAgree(in::FoldedFn fn, in::FoldedFn fn_blocked, const in::FoldedParams& plain,
                                     const in::FoldedParams& blk, const std::vector<float>& x, size_t stride) {
  const size_t cout = plain.out_channels;
  std::vector<float> y3(3 * cout), y2(2 * cout), y1(cout), yb(3 * cout);
  fn(plain, 3, x.data(), stride, y3.data(), cout);
  fn(plain, 2, x.data() + stride, stride, y2.data(), cout);
  fn(plain, 1, x.data() + 2 * stride, stride, y1.data(), cout);
  fn_blocked(blk, 3, x.data(), stride, yb.data(), cout);
  CHECK(std::memcmp(y3.data(), yb.data(), y3.size() * sizeof(float)) == 0);
  CHECK(std::memcmp(y3.data() + cout, y2.data(), cout * sizeof(float)) == 0);
  CHECK(std::memcmp(y3.data() + 2 * cout, y2.data() + cout, cout * sizeof(float)) == 0);
  CHECK(std::memcmp(y3.data() + 2 * cout, y1.data(), cout * sizeof(float)) == 0);
  std::vector<float> y6(6 * cout), alone(cout);
  fn(plain, 6, x.data(), stride, y6.data(), cout);
  for (uint32_t b = 0; b < 6; ++b) {
    fn(plain, 1, x.data() + b * stride, stride, alone.data(), cout);
    CHECK(std::memcmp(y6.data() + b * cout, alone.data(), cout * sizeof(float)) == 0);
  }
  fn_blocked(blk, 6, x.data(), stride, y6.data(), cout);
  CHECK(std::memcmp(y6.data(), y3.data(), 3 * cout * sizeof(float)) == 0);
  return y3;
}

// The weights of one geometry (fp32 or int8, in `layout`) stored trimmed by the exporter's own
// TrimFoldedKernels; Into points a FoldedParams at them.
struct Trimmed {
  trajcast::formats::LayerSpec spec;
  Trimmed(const Geometry& g, FL layout, const std::vector<float>* w, const std::vector<int8_t>* q) {
    spec.kind = trajcast::formats::LayerKind::kFoldedConvPool;
    spec.steps = g.steps, spec.in = g.cin, spec.out = g.cout, spec.window = g.window, spec.window_left = g.left;
    spec.kernel_of_step.assign(g.kos, g.kos + g.steps);
    spec.bias.assign(size_t{g.nk} * g.cout, 0.0f);
    spec.weight_layout = layout;
    if (w) spec.weights = *w;
    if (q) spec.weights_i8 = *q;
    trajcast::exporter::TrimFoldedKernels(&spec);
  }
  void Into(in::FoldedParams* p) const {
    if (p->kernels) p->kernels = spec.weights.data();
    if (p->kernels_i8) p->kernels_i8 = spec.weights_i8.data();
    p->first_tap = spec.kernel_first_tap.data();
    p->first_row = spec.kernel_first_row.data();
  }
};

}  // namespace

TEST_SUITE("runtime.kernels") {
  TEST_CASE("the folded op matches its double formula for fp32, fp16 and int8 weights, plain and blocked, on every path") {
    // steps 11, window 5 (2 left), 3 distinct kernels, 2 input channels. Plain: 83 output channels
    // (4-vector blocks, single vectors and a scalar tail); blocked by 16: 80 (4-vector blocks and
    // single vectors on every set, 16-channel blocks straddling a 64-channel reference block).
    std::vector<uint32_t> kos(11, 1);
    kos[0] = 0;
    kos[1] = 2;
    kos[10] = 2;
    const uint32_t batch = 5;  // four vehicles at once, then one alone
    for (const FL layout : {FL::kPlain, FL::kBlocked16}) {
      const bool blocked = layout == FL::kBlocked16;
      CAPTURE(blocked);
      const Geometry g{11, 5, 2, 2, blocked ? 80u : 83u, 3, kos.data()};
      const size_t stride = g.steps * g.cin + 4;
      const std::vector<float> x = RandomVector(batch * stride, 23);
      const Weights wt(g, layout);
      if (blocked) CHECK(wt.stored32 != wt.w);  // the layouts differ
      for (const in::KernelSet* set : Sets()) {
        CAPTURE(set->name);
        for (int precision : {32, 16, 8}) {
          CAPTURE(precision);
          const in::FoldedFn fn = FoldedVariant(*set, TypeOf(precision), blocked);
          const in::FoldedParams p = wt.Params(g, precision, blocked);
          std::vector<float> y(batch * size_t{g.cout}, -999.0f);
          fn(p, batch, x.data(), stride, y.data(), g.cout);
          // One vehicle alone gives the same bits as inside the batch (the determinism rule).
          std::vector<float> y1(g.cout, -999.0f);
          fn(p, 1, x.data() + stride, stride, y1.data(), g.cout);
          CHECK(std::memcmp(y1.data(), y.data() + g.cout, g.cout * sizeof(float)) == 0);
          const float* wf = precision == 16 ? wt.w16f.data() : wt.w.data();
          const int8_t* q = precision == 8 ? wt.q.data() : nullptr;
          CHECK(WorstError(g, wf, q, wt.scales.data(), wt.bias.data(), x.data(), stride, y.data(), batch) < 1e-5);
        }
      }
    }
    CHECK(in::PrepareFolded(11, 2, 83, 5, 2).multiply_adds == in::ValidTaps(11, 5, 2) * 2 * 83);
    CHECK(in::ValidTaps(11, 5, 2) == 11u * 5 - 6);  // 3 taps missing at each end
  }

  TEST_CASE("the folded op groups positions (edge pairs, interior runs) without changing a bit, on every path") {
    // Edges that pair up (window 5, 2 left), edges that do not (window 4, 1 left: 1 cut at the
    // start, 2 at the end), no whole window at all (3 steps, window 7), every window whole
    // (window 1), interior runs broken by a change of kernel, and 3 input channels (the generic
    // inner loop). Each against the double formula, fp32 and int8.
    const std::vector<Shape> shapes = {
        {11, 5, 2, 2, {0, 2, 1, 1, 1, 1, 1, 1, 1, 3, 4}},
        {12, 4, 1, 2, {0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 2, 3}},
        {3, 7, 3, 2, {0, 1, 2}},
        {6, 1, 0, 2, {0, 0, 0, 0, 0, 0}},
        {20, 5, 2, 2, {0, 1, 2, 2, 2, 3, 3, 2, 2, 2, 2, 2, 3, 2, 2, 2, 2, 2, 1, 0}},
        {11, 5, 2, 3, {0, 1, 2, 2, 2, 2, 2, 2, 2, 1, 0}},
    };
    for (const Shape& sh : shapes) {
      CAPTURE(sh.steps);
      CAPTURE(sh.window);
      CAPTURE(sh.cin);
      const Geometry g{sh.steps, sh.window, sh.left, sh.cin, 80, 5, sh.kos.data()};
      const size_t stride = size_t{sh.steps} * sh.cin + 3;
      const std::vector<float> x = RandomVector(6 * stride, 31 + sh.steps);  // 6 vehicles: a four and a pair
      const std::vector<float> w = RandomVector(g.count(), 32 + sh.window);
      const std::vector<float> bias = RandomVector(size_t{g.nk} * g.cout, 33);
      const std::vector<float> blocked = InLayout(g, FL::kBlocked16, w);
      // The int8 run: q = w * 50 rounded, scale 0.02 for every (kernel, channel), so q * scale ~ w.
      std::vector<int8_t> q(w.size());
      for (size_t j = 0; j < w.size(); ++j) q[j] = int8_t(std::clamp(std::lround(w[j] * 50.0f), -127L, 127L));
      const std::vector<int8_t> q_blocked = InLayout(g, FL::kBlocked16, q);
      const std::vector<float> scales(size_t{g.nk} * g.cout, 0.02f);
      for (const in::KernelSet* set : Sets()) {
        for (const bool int8 : {false, true}) {
          CAPTURE(set->name);
          CAPTURE(int8);
          in::FoldedParams plain{g.steps, g.cin,   g.cout,  g.window,    g.left, g.kos, w.data(),
                                 nullptr, nullptr, nullptr, bias.data(), g.nk,   in::WeightLayout::kPlain,
                                 nullptr, nullptr};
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
          const std::vector<float> y3 =
              CheckBatchesAgree(FoldedVariant(*set, wt, false), FoldedVariant(*set, wt, true), plain, blk, x, stride);
          const int8_t* qp = int8 ? q.data() : nullptr;
          CHECK(WorstError(g, w.data(), qp, scales.data(), bias.data(), x.data(), stride, y3.data(), 3) < kTol);
          // Trimmed kernels (schema 1.7): the same bits, plain and blocked.
          const Trimmed tp(g, FL::kPlain, int8 ? nullptr : &w, int8 ? &q : nullptr);
          const Trimmed tb(g, FL::kBlocked16, int8 ? nullptr : &blocked, int8 ? &q_blocked : nullptr);
          CHECK(tp.spec.kernel_first_row.back() <= g.nk * g.window * g.cin);
          for (const bool blocked_layout : {false, true}) {
            const Trimmed& tr = blocked_layout ? tb : tp;
            in::FoldedParams pt = blocked_layout ? blk : plain;
            tr.Into(&pt);
            std::vector<float> yt(3 * size_t{g.cout});
            FoldedVariant(*set, wt, blocked_layout)(pt, 3, x.data(), stride, yt.data(), g.cout);
            CHECK(std::memcmp(yt.data(), y3.data(), yt.size() * sizeof(float)) == 0);
          }
        }
      }
    }
  }
}
