#include "toolchain/export/fold.h"

#include "toolchain/export/fold_linear.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace trajcast::exporter {
namespace {

using internal::AverageMembers;
using internal::CanFoldFlatten;
using internal::CollapsesEnsemble;
using internal::FlattenDense;
using internal::InputChannels;

// Binary16 bits of each weight (rounded to float first, as the fp32 file would hold it); a weight
// that overflows to infinity is refused, naming the kind ("folded", "dense").
template <typename T>
std::vector<uint16_t> ToHalves(const std::vector<T>& weights, const char* kind) {
  std::vector<uint16_t> out;
  out.reserve(weights.size());
  for (T v : weights) {
    const uint16_t h = FloatToHalf(float(v));
    if ((h & 0x7c00u) == 0x7c00u)
      throw std::runtime_error(std::string("a ") + kind + " weight overflows float16; export with fp32 weights");
    out.push_back(h);
  }
  return out;
}

// Symmetric per-output quantisation of a Dense (schema 1.6): scale = max |w| over the row / 127,
// rounded to float first so q is chosen against the scale the runtime multiplies by.
void QuantiseDenseInt8(formats::LayerSpec* l) {
  l->weight_type = formats::WeightType::kInt8;
  l->weight_scales.assign(l->out, 0.0f);
  l->weights_i8.resize(l->weights.size());
  for (size_t o = 0; o < l->out; ++o) {
    double m = 0.0;
    for (size_t i = 0; i < l->in; ++i) m = std::max(m, std::abs(double(l->weights[o * l->in + i])));
    const float scale = float(m / 127.0);
    l->weight_scales[o] = scale;
    for (size_t i = 0; i < l->in; ++i) {
      const double q = scale > 0.0f ? std::nearbyint(double(l->weights[o * l->in + i]) / double(scale)) : 0.0;
      l->weights_i8[o * l->in + i] = int8_t(std::clamp(q, -127.0, 127.0));
    }
  }
  l->weights.clear();
}

// With fp16 or int8 folded weights (and reduced_dense), every Dense of a folded network in binary16,
// or in int8 for int8 weights in the Cortex-M7 order (kTapPairs4: its SMLAD dense kernel).
void ReduceDense(const FoldOptions& options, std::vector<formats::LayerSpec>* layers) {
  if (!options.reduced_dense || options.weights == formats::WeightType::kFloat32) return;
  const bool int8 = options.weights == formats::WeightType::kInt8 && options.layout == formats::WeightLayout::kTapPairs4;
  for (formats::LayerSpec& l : *layers) {
    if (l.kind != formats::LayerKind::kDense || l.weight_type != formats::WeightType::kFloat32) continue;
    if (int8) {
      QuantiseDenseInt8(&l);
      continue;
    }
    l.weight_type = formats::WeightType::kFloat16;
    l.weights_f16 = ToHalves(l.weights, "dense");
    l.weights.clear();
  }
}

using formats::Activation;
using formats::LayerKind;
using formats::LayerSpec;
using formats::NetworkSpec;

// The affine map of every position of one layer's output, over the final input window:
// a[((t * C + c) * R + d) * J + j] is the weight of input x[t - left + d][j], b[t * C + c] the offset;
// J = the network's input channels (2 = x, y; 4 with the box w, h).
struct AffineSeq {
  uint32_t channels = 0;
  std::vector<double> a, b;
};

struct Folded {
  LayerSpec conv;  // FoldedConvPool
  size_t first_dense = 0;
};

// The conv layers at the head of the network and their joint receptive field: an output at t
// reads the inputs t - left .. t + right.
struct ConvStack {
  size_t layers = 0;
  int64_t left = 0, right = 0;
};

ConvStack ConvWindow(const NetworkSpec& net) {
  ConvStack c;
  for (const LayerSpec& l : net.layers) {
    if (l.kind != LayerKind::kConv1D) break;
    ++c.layers;
    c.left += (int64_t{l.kernel_size} - 1) / 2;
    c.right += int64_t{l.kernel_size} - 1 - (int64_t{l.kernel_size} - 1) / 2;
  }
  return c;
}

// The affine maps of the last conv layer's outputs at every one of T positions, composed layer by
// layer from the identity on the inputs (window R = left + right + 1).
AffineSeq ComposeConvs(const NetworkSpec& net, const ConvStack& stack, int64_t T) {
  const int64_t R = stack.left + stack.right + 1;
  const size_t J = net.layers.at(0).in;
  AffineSeq cur;
  cur.channels = uint32_t(J);
  cur.a.assign(size_t(T) * J * size_t(R) * J, 0.0);
  cur.b.assign(size_t(T) * J, 0.0);
  for (int64_t t = 0; t < T; ++t)
    for (size_t j = 0; j < J; ++j) cur.a[((size_t(t) * J + j) * size_t(R) + size_t(stack.left)) * J + j] = 1.0;
  // Nonzero window of the current layer's maps, in final-window coordinates: [lo, hi].
  int64_t lo = stack.left, hi = stack.left;
  for (size_t li = 0; li < stack.layers; ++li) {
    const LayerSpec& l = net.layers[li];
    const int64_t K = l.kernel_size, pad = (K - 1) / 2;
    const size_t cin = l.in, cout = l.out;
    AffineSeq next;
    next.channels = l.out;
    next.a.assign(size_t(T) * cout * size_t(R) * J, 0.0);
    next.b.assign(size_t(T) * cout, 0.0);
    for (int64_t t = 0; t < T; ++t) {
      for (size_t oc = 0; oc < cout; ++oc) {
        double bias = l.bias[oc];
        double* dst = &next.a[(size_t(t) * cout + oc) * size_t(R) * J];
        for (int64_t k = 0; k < K; ++k) {
          const int64_t s = t + k - pad;
          if (s < 0 || s >= T) continue;  // zero padding: that activation is 0, not its affine value
          const int64_t shift = k - pad;
          for (size_t i = 0; i < cin; ++i) {
            const double w = l.weights[(oc * size_t(K) + size_t(k)) * cin + i];
            bias += w * cur.b[size_t(s) * cin + i];
            const double* src = &cur.a[(size_t(s) * cin + i) * size_t(R) * J];
            for (int64_t d = lo; d <= hi; ++d) {  // source offset d is d + shift from t
              for (size_t j = 0; j < J; ++j) dst[size_t(d + shift) * J + j] += w * src[size_t(d) * J + j];
            }
          }
        }
        next.b[size_t(t) * cout + oc] = bias;
      }
    }
    lo -= pad;
    hi += K - 1 - pad;
    cur = std::move(next);
  }
  return cur;
}

// One kernel per distinct map; interior positions are computed by identical arithmetic, so they
// compare equal bit for bit and share one kernel. Sets fc->kernel_of_step; returns the
// representative position of each kernel.
std::vector<int64_t> ShareKernels(const AffineSeq& cur, int64_t T, size_t per_a, LayerSpec* fc) {
  const size_t C = cur.channels;
  std::vector<int64_t> rep;
  for (int64_t t = 0; t < T; ++t) {
    uint32_t k = 0;
    for (; k < rep.size(); ++k) {
      const int64_t r = rep[k];
      if (std::memcmp(&cur.a[size_t(r) * per_a], &cur.a[size_t(t) * per_a], per_a * sizeof(double)) == 0 &&
          std::memcmp(&cur.b[size_t(r) * C], &cur.b[size_t(t) * C], C * sizeof(double)) == 0) {
        break;
      }
    }
    if (k == rep.size()) rep.push_back(t);
    fc->kernel_of_step.push_back(k);
  }
  return rep;
}

// Symmetric per-channel quantisation: one scale per kernel and output channel, max |w| / 127 over
// its window, rounded to float first so q is chosen against the scale the runtime multiplies by.
// (Scales below the maximum, clipping the largest weight, measured no better on a KITTI-trained
// model: a window holds only 30 weights.) All-zero channels get scale 0.
void QuantiseInt8(const std::vector<double>& w, size_t K, size_t R, size_t J, size_t C, LayerSpec* fc) {
  fc->weight_scales.assign(K * C, 0.0f);
  for (size_t k = 0; k < K; ++k)
    for (size_t c = 0; c < C; ++c) {
      double m = 0.0;
      for (size_t d = 0; d < R; ++d)
        for (size_t j = 0; j < J; ++j)
          m = std::max(m, std::abs(w[formats::FoldedWeightIndex(fc->weight_layout, K, R, J, C, k, d, j, c)]));
      fc->weight_scales[k * C + c] = float(m / 127.0);
    }
  fc->weights_i8.resize(w.size());
  for (size_t k = 0; k < K; ++k)
    for (size_t d = 0; d < R; ++d)
      for (size_t j = 0; j < J; ++j)
        for (size_t c = 0; c < C; ++c) {
          const size_t at = formats::FoldedWeightIndex(fc->weight_layout, K, R, J, C, k, d, j, c);
          const double s = fc->weight_scales[k * C + c];
          const double q = s > 0.0 ? std::nearbyint(w[at] / s) : 0.0;
          fc->weights_i8[at] = int8_t(std::clamp(q, -127.0, 127.0));
        }
}

// The untrimmed weights `from` (layout of l, every kernel `window` taps) moved into l's trimmed rows.
template <typename T>
std::vector<T> TrimmedCopy(const LayerSpec& l, const std::vector<T>& from) {
  if (from.empty()) return from;
  const size_t K = l.bias.size() / l.out;
  std::vector<T> to(size_t(l.kernel_first_row.back()) * l.out);
  for (size_t k = 0; k < K; ++k)
    for (size_t d = 0; d < l.window; ++d) {
      if (!formats::FoldedStoresTap(l, k, d)) continue;
      for (size_t i = 0; i < l.in; ++i)
        for (size_t c = 0; c < l.out; ++c)
          to[formats::FoldedWeightIndex(l, k, d, i, c)] =
              from[formats::FoldedWeightIndex(l.weight_layout, K, l.window, l.in, l.out, k, d, i, c)];
    }
  return to;
}

}  // namespace

void TrimFoldedKernels(LayerSpec* l) {
  if (l->kind != LayerKind::kFoldedConvPool || !l->kernel_first_row.empty()) return;
  const size_t K = l->bias.size() / l->out;
  const int64_t T = l->steps, R = l->window, left = l->window_left;
  std::vector<int64_t> lo(K, R), hi(K, 0);
  for (int64_t t = 0; t < T; ++t) {  // the taps of position t inside [0, T)
    const size_t k = l->kernel_of_step.at(size_t(t));
    lo[k] = std::min(lo[k], std::max<int64_t>(0, left - t));
    hi[k] = std::max(hi[k], std::min<int64_t>(R, T - t + left));
  }
  l->kernel_first_tap.assign(K, 0);
  l->kernel_first_row.assign(K + 1, 0);
  for (size_t k = 0; k < K; ++k) {
    const int64_t taps = hi[k] > lo[k] ? hi[k] - lo[k] : 0;
    l->kernel_first_tap[k] = uint32_t(taps > 0 ? lo[k] : 0);
    l->kernel_first_row[k + 1] = l->kernel_first_row[k] + uint32_t(taps) * l->in;
  }
  l->weights = TrimmedCopy(*l, l->weights);
  l->weights_f16 = TrimmedCopy(*l, l->weights_f16);
  l->weights_i8 = TrimmedCopy(*l, l->weights_i8);
}

namespace {

Folded FoldConvs(const NetworkSpec& net, uint32_t steps, const FoldOptions& o) {
  const ConvStack stack = ConvWindow(net);
  const int64_t T = steps, R = stack.left + stack.right + 1;
  const size_t J = net.layers.at(0).in;
  const AffineSeq cur = ComposeConvs(net, stack, T);
  const size_t C = cur.channels, per_a = C * size_t(R) * J;
  Folded f;
  LayerSpec& fc = f.conv;
  fc.kind = LayerKind::kFoldedConvPool;
  fc.steps = steps;
  fc.in = uint32_t(J);
  fc.out = cur.channels;
  fc.window = uint32_t(R);
  fc.window_left = uint32_t(stack.left);
  fc.weight_type = o.weights;
  const std::vector<int64_t> rep = ShareKernels(cur, T, per_a, &fc);
  // Plain [num_kernels][R][J][C] or Blocked16 [C/16][num_kernels][R][J][16]: the order the kernels
  // read; the Cortex-M7 order (TapPairs4, int8 only: [C/4][num_kernels][R*J/2][2][2][2]) where it
  // applies, else as Blocked16.
  const bool pairs = o.layout == formats::WeightLayout::kTapPairs4;
  if (pairs && o.weights == formats::WeightType::kInt8 && C % 4 == 0 && J % 2 == 0) {
    fc.weight_layout = formats::WeightLayout::kTapPairs4;
  } else {
    fc.weight_layout = (o.layout == formats::WeightLayout::kBlocked16 || pairs) && C % 16 == 0
                           ? formats::WeightLayout::kBlocked16
                           : formats::WeightLayout::kPlain;
  }
  std::vector<double> w(rep.size() * size_t(R) * J * C);
  for (size_t k = 0; k < rep.size(); ++k)
    for (int64_t d = 0; d < R; ++d)
      for (size_t j = 0; j < J; ++j)
        for (size_t c = 0; c < C; ++c)
          w[formats::FoldedWeightIndex(fc.weight_layout, rep.size(), size_t(R), J, C, k, size_t(d), j, c)] =
              cur.a[((size_t(rep[k]) * C + c) * size_t(R) + size_t(d)) * J + j];
  for (size_t k = 0; k < rep.size(); ++k)
    for (size_t c = 0; c < C; ++c) fc.bias.push_back(float(cur.b[size_t(rep[k]) * C + c]));
  if (o.weights == formats::WeightType::kFloat16) {
    fc.weights_f16 = ToHalves(w, "folded");
  } else if (o.weights == formats::WeightType::kInt8) {
    QuantiseInt8(w, rep.size(), size_t(R), J, C, &fc);
  } else {
    fc.weights.assign(w.begin(), w.end());
  }
  if (o.trim_taps) TrimFoldedKernels(&fc);
  f.first_dense = stack.layers + 1;  // after the pool
  return f;
}

// Conv1D+ (all linear) -> GlobalMaxPool1D -> Dense*: the FoldedConvPool form.
bool CanFoldPool(const NetworkSpec& net) {
  size_t i = 0;
  while (i < net.layers.size() && net.layers[i].kind == LayerKind::kConv1D) {
    if (net.layers[i].activation != Activation::kLinear) return false;
    ++i;
  }
  if (i == 0 || i >= net.layers.size() || net.layers[i].kind != LayerKind::kGlobalMaxPool1D) return false;
  for (++i; i < net.layers.size(); ++i) {
    if (net.layers[i].kind != LayerKind::kDense) return false;
  }
  return true;
}

// Int8 storage only: the input channels balanced first, exactly. The folded weights of input
// channel i scale with 1 / input_std[i], so inputs normalised by very different stds (x and y on
// KITTI: 24 and 5 px) give one channel's weights several times the other's, and one int8 scale per
// kernel and output channel, set by the larger, leaves the smaller few levels. Multiplying
// input_std[i] and the first conv's channel-i weights by the same g_i changes no forecast (exact
// up to one float rounding of each) and gives every channel folded weights of the same size:
// g_i = (geometric mean of m) / m_i, m_i = the mean over networks, kernels and output channels of
// the largest |folded weight| of channel i.
formats::ModelSpec BalanceInputChannels(const formats::ModelSpec& spec) {
  const size_t J = spec.normalization.input_std.size();
  std::vector<double> m(J, 0.0);
  size_t columns = 0;
  FoldOptions fp32;
  fp32.weights = formats::WeightType::kFloat32;
  fp32.layout = formats::WeightLayout::kPlain;
  fp32.trim_taps = false;  // indexed below as [K][window][J][C]
  for (const NetworkSpec& net : spec.networks) {
    if (!CanFoldPool(net)) continue;
    const LayerSpec f = FoldConvs(net, spec.alpha, fp32).conv;
    if (f.in != J) return spec;
    const size_t K = f.bias.size() / f.out;
    for (size_t k = 0; k < K; ++k)
      for (size_t c = 0; c < f.out; ++c, ++columns)
        for (size_t j = 0; j < J; ++j) {
          double mx = 0.0;
          for (size_t d = 0; d < f.window; ++d) {
            const size_t at = formats::FoldedWeightIndex(f.weight_layout, K, f.window, J, f.out, k, d, j, c);
            mx = std::max(mx, double(std::abs(f.weights[at])));
          }
          m[j] += mx;
        }
  }
  double log_mean = 0.0;
  for (double& v : m) {
    if (columns == 0 || !(v > 0.0)) return spec;  // nothing folds, or a channel the network ignores
    v /= double(columns);
    log_mean += std::log(v) / double(J);
  }
  formats::ModelSpec out = spec;
  std::vector<float>& std_dev = out.normalization.input_std;
  for (size_t j = 0; j < J; ++j) {
    const float balanced = float(double(std_dev[j]) * std::exp(log_mean) / m[j]);
    if (!(balanced > 0.0f) || !std::isfinite(balanced)) return spec;
    const double g = double(balanced) / double(std_dev[j]);  // the factor the stored std really got
    std_dev[j] = balanced;
    for (NetworkSpec& net : out.networks) {
      LayerSpec& first = net.layers.front();
      if (first.kind != LayerKind::kConv1D || first.in != J) return spec;
      for (size_t o = 0; o < first.out; ++o)
        for (size_t k = 0; k < first.kernel_size; ++k) {
          float& w = first.weights[formats::ConvWeightIndex(first.weight_layout, first.kernel_size, J, o, k, j)];
          w = float(double(w) * g);
        }
    }
  }
  return out;
}

}  // namespace

bool CanFold(const NetworkSpec& net) { return CanFoldPool(net) || CanFoldFlatten(net); }

bool CanFold(const formats::ModelSpec& spec) {
  if (spec.networks.empty()) return false;
  for (const NetworkSpec& n : spec.networks) {
    if (!CanFold(n)) return false;
  }
  return true;
}

formats::ModelSpec FoldModel(const formats::ModelSpec& spec_in, const FoldOptions& options) {
  const formats::ModelSpec spec = options.weights == formats::WeightType::kInt8 ? BalanceInputChannels(spec_in) : spec_in;
  formats::ModelSpec out = spec;
  out.schema_minor = kSchemaMinor;
  if (CollapsesEnsemble(spec)) {  // K members -> one, ensemble_size 1
    out.networks.clear();
    for (size_t j = 0; j < spec.networks.size() / spec.ensemble_size; ++j) out.networks.push_back(AverageMembers(spec, j));
    out.ensemble_size = 1;
  }
  const bool collapsed = out.ensemble_size != spec.ensemble_size;
  for (NetworkSpec& net : out.networks) {
    if (CanFoldFlatten(net)) {  // one Dense of the window (already, after a collapse)
      if (!collapsed) net.layers = FlattenDense(internal::AffineOf(net, spec.alpha, InputChannels(spec)));
      ReduceDense(options, &net.layers);
      continue;
    }
    if (!CanFoldPool(net)) continue;  // copied unchanged
    Folded f = FoldConvs(net, spec.alpha, options);
    std::vector<LayerSpec> layers{std::move(f.conv)};
    bool linear = true;
    for (size_t i = f.first_dense; i < net.layers.size(); ++i) linear = linear && net.layers[i].activation == Activation::kLinear;
    if (!options.fold_dense || !linear || net.layers.size() - f.first_dense <= 1) {
      for (size_t i = f.first_dense; i < net.layers.size(); ++i) layers.push_back(net.layers[i]);
    } else {
      // y = W_n (... (W_1 x + b_1) ...) + b_n = M x + c, in double.
      const size_t C = layers[0].out;
      std::vector<double> M(C * C, 0.0), c(C, 0.0);
      for (size_t i = 0; i < C; ++i) M[i * C + i] = 1.0;
      size_t rows = C;
      for (size_t li = f.first_dense; li < net.layers.size(); ++li) {
        const LayerSpec& d = net.layers[li];
        std::vector<double> M2(size_t(d.out) * C, 0.0), c2(d.out);
        for (size_t o = 0; o < d.out; ++o) {
          double acc = d.bias[o];
          for (size_t r = 0; r < rows; ++r) {
            const double w = d.weights[o * d.in + r];
            acc += w * c[r];
            const double* src = &M[r * C];
            double* dst = &M2[o * C];
            for (size_t k = 0; k < C; ++k) dst[k] += w * src[k];
          }
          c2[o] = acc;
        }
        M = std::move(M2);
        c = std::move(c2);
        rows = d.out;
      }
      LayerSpec dense;
      dense.kind = LayerKind::kDense;
      dense.in = uint32_t(C);
      dense.out = uint32_t(rows);
      dense.weights.assign(M.begin(), M.end());
      dense.bias.assign(c.begin(), c.end());
      layers.push_back(std::move(dense));
    }
    ReduceDense(options, &layers);
    net.layers = std::move(layers);
  }
  return out;
}

void PackConvLayers(formats::ModelSpec* spec, formats::WeightLayout layout) {
  for (NetworkSpec& net : spec->networks) {
    for (LayerSpec& l : net.layers) {
      if (l.kind != LayerKind::kConv1D) continue;
      const bool blocked = layout == formats::WeightLayout::kBlocked16 || layout == formats::WeightLayout::kTapPairs4;
      const formats::WeightLayout to =
          blocked && l.out % 16 == 0 ? formats::WeightLayout::kBlocked16 : formats::WeightLayout::kPlain;
      if (to == l.weight_layout) continue;
      std::vector<float> w(l.weights.size());
      for (size_t o = 0; o < l.out; ++o)
        for (size_t k = 0; k < l.kernel_size; ++k)
          for (size_t i = 0; i < l.in; ++i)
            w[formats::ConvWeightIndex(to, l.kernel_size, l.in, o, k, i)] =
                l.weights[formats::ConvWeightIndex(l.weight_layout, l.kernel_size, l.in, o, k, i)];
      l.weights = std::move(w);
      l.weight_layout = to;
    }
  }
}

uint16_t FloatToHalf(float f) {
  uint32_t x;
  std::memcpy(&x, &f, sizeof x);
  const uint16_t sign = uint16_t((x >> 16) & 0x8000u);
  const uint32_t abs = x & 0x7fffffffu;
  if (abs >= 0x7f800000u) return uint16_t(sign | 0x7c00u | (abs > 0x7f800000u ? 0x200u : 0u));
  if (abs >= 0x477ff000u) return uint16_t(sign | 0x7c00u);  // rounds past 65504
  if (abs < 0x38800000u) {                                  // below 2^-14: subnormal or zero
    float a;
    std::memcpy(&a, &abs, sizeof a);
    return uint16_t(sign | uint16_t(std::nearbyint(double(a) * 16777216.0)));
  }
  const uint32_t rounded = abs + 0xfffu + ((abs >> 13) & 1u);
  return uint16_t(sign | ((rounded - 0x38000000u) >> 13));
}

}  // namespace trajcast::exporter
