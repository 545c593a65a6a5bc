#include "toolchain/export/fold_linear.h"

#include <algorithm>
#include <cstdint>
#include <utility>

namespace trajcast::exporter::internal {

using formats::Activation;
using formats::LayerKind;
using formats::LayerSpec;
using formats::NetworkSpec;

namespace {

// The network in double on x ([T][J] flattened), biases included or not: with them off the
// network is its linear part alone, so the map is composed exactly in double, never by differences.
std::vector<double> RunLinear(const NetworkSpec& net, std::vector<double> x, size_t T, size_t J, bool bias) {
  size_t ch = J;
  for (const LayerSpec& l : net.layers) {
    if (l.kind == LayerKind::kConv1D) {
      std::vector<double> y(T * l.out, 0.0);
      const int64_t pad = (int64_t{l.kernel_size} - 1) / 2;
      for (size_t t = 0; t < T; ++t)
        for (size_t o = 0; o < l.out; ++o) {
          double a = bias ? double(l.bias[o]) : 0.0;
          for (size_t k = 0; k < l.kernel_size; ++k) {
            const int64_t u = int64_t(t) + int64_t(k) - pad;
            if (u < 0 || u >= int64_t(T)) continue;
            for (size_t i = 0; i < ch; ++i)
              a += double(l.weights[formats::ConvWeightIndex(l.weight_layout, l.kernel_size, ch, o, k, i)]) *
                   x[size_t(u) * ch + i];
          }
          y[t * l.out + o] = a;
        }
      x = std::move(y);
      ch = l.out;
    } else if (l.kind == LayerKind::kDense) {
      std::vector<double> y(l.out, 0.0);
      for (size_t o = 0; o < l.out; ++o) {
        double a = bias ? double(l.bias[o]) : 0.0;
        for (size_t i = 0; i < l.in; ++i) a += double(l.weights[o * l.in + i]) * x[i];
        y[o] = a;
      }
      x = std::move(y);
    }  // Flatten: [T][C] row-major already is the [T * C] vector
  }
  return x;
}

}  // namespace

bool CanFoldFlatten(const NetworkSpec& net) {
  size_t i = 0;
  while (i < net.layers.size() && net.layers[i].kind == LayerKind::kConv1D) {
    if (net.layers[i].activation != Activation::kLinear) return false;
    ++i;
  }
  if (i >= net.layers.size() || net.layers[i].kind != LayerKind::kFlatten || i + 1 == net.layers.size()) return false;
  for (++i; i < net.layers.size(); ++i) {
    if (net.layers[i].kind != LayerKind::kDense || net.layers[i].activation != Activation::kLinear) return false;
  }
  return true;
}


Affine AffineOf(const NetworkSpec& net, size_t T, size_t J) {
  Affine a;
  a.in = T * J;
  a.c = RunLinear(net, std::vector<double>(a.in, 0.0), T, J, true);
  a.out = a.c.size();
  a.M.assign(a.out * a.in, 0.0);
  for (size_t j = 0; j < a.in; ++j) {  // column j: the linear part on the unit vector e_j
    std::vector<double> e(a.in, 0.0);
    e[j] = 1.0;
    const std::vector<double> col = RunLinear(net, std::move(e), T, J, false);
    for (size_t o = 0; o < a.out; ++o) a.M[o * a.in + j] = col[o];
  }
  return a;
}

// Flatten -> one Dense (T * J -> out), the map rounded once to float.
std::vector<LayerSpec> FlattenDense(const Affine& a) {
  LayerSpec flatten;
  flatten.kind = LayerKind::kFlatten;
  LayerSpec dense;
  dense.kind = LayerKind::kDense;
  dense.in = uint32_t(a.in);
  dense.out = uint32_t(a.out);
  dense.weights.assign(a.M.begin(), a.M.end());
  dense.bias.assign(a.c.begin(), a.c.end());
  return {flatten, dense};
}

size_t InputChannels(const formats::ModelSpec& spec) { return spec.input_features.size() == 4 ? 4 : 2; }

// An ensemble (schema 1.6) of joint or independent members whose networks all CanFoldFlatten is one
// network set: the mean of the members' positions is the shared denormalisation of the mean of
// their affine maps (the iterative rollout is not: each member feeds back its own predictions).
bool CollapsesEnsemble(const formats::ModelSpec& spec) {
  if (spec.ensemble_size <= 1 || spec.strategy == Strategy::kIterative) return false;
  if (spec.networks.size() % spec.ensemble_size != 0) return false;
  for (const NetworkSpec& n : spec.networks) {
    if (!CanFoldFlatten(n)) return false;
  }
  return true;
}

// Network j of the collapsed set: the exact average, in double, of every member's network j.
NetworkSpec AverageMembers(const formats::ModelSpec& spec, size_t j) {
  const size_t K = spec.ensemble_size, N = spec.networks.size() / K, T = spec.alpha, J = InputChannels(spec);
  Affine mean;
  for (size_t m = 0; m < K; ++m) {
    const Affine a = AffineOf(spec.networks[m * N + j], T, J);
    if (m == 0) {
      mean = a;
      std::fill(mean.M.begin(), mean.M.end(), 0.0);
      std::fill(mean.c.begin(), mean.c.end(), 0.0);
    }
    for (size_t i = 0; i < a.M.size(); ++i) mean.M[i] += a.M[i] / double(K);
    for (size_t i = 0; i < a.c.size(); ++i) mean.c[i] += a.c[i] / double(K);
  }
  NetworkSpec net = spec.networks[j];
  net.layers = FlattenDense(mean);
  return net;
}

}  // namespace trajcast::exporter::internal
