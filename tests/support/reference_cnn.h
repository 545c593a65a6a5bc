// The one double-precision reference of the paper's CNN family that the tests check against:
// Conv1D (zero 'same' padding, stride 1), global max pool over time, Dense, linear or ReLU,
// written from the layer definitions alone (plain loops). The runtime's tests feed it a model
// file's layers (tests/support/model_fixtures.h), the CNN's tests its double copy of the
// parameters (tests/nn/reference.h), so both compare against the same arithmetic.
#ifndef TRAJCAST_TESTS_SUPPORT_REFERENCE_CNN_H_
#define TRAJCAST_TESTS_SUPPORT_REFERENCE_CNN_H_

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "formats/model_file.h"

namespace trajcast::testing {

// Weights in the model file's layouts: Conv1D [out][kernel][in], Dense [out][in]; bias [out].
struct RefLayer {
  formats::LayerKind kind = formats::LayerKind::kDense;
  size_t in = 0, out = 0, kernel = 0;
  bool relu = false;
  const double* weights = nullptr;
  const double* bias = nullptr;
};

// x: [steps][2] -> the network's output (after a pool: [features]).
inline std::vector<double> RefRun(const std::vector<RefLayer>& layers, std::vector<double> x, size_t steps) {
  size_t channels = 2;
  for (const RefLayer& l : layers) {
    if (l.kind == formats::LayerKind::kConv1D) {
      std::vector<double> y(steps * l.out, 0.0);
      const long pad = (static_cast<long>(l.kernel) - 1) / 2;
      for (size_t t = 0; t < steps; ++t) {
        for (size_t o = 0; o < l.out; ++o) {
          double acc = l.bias[o];
          for (size_t k = 0; k < l.kernel; ++k) {
            const long src = static_cast<long>(t) + static_cast<long>(k) - pad;
            if (src < 0 || src >= static_cast<long>(steps)) continue;  // zero padding
            for (size_t i = 0; i < l.in; ++i) acc += l.weights[(o * l.kernel + k) * l.in + i] * x[size_t(src) * l.in + i];
          }
          y[t * l.out + o] = l.relu && acc < 0 ? 0.0 : acc;
        }
      }
      x.swap(y);
      channels = l.out;
    } else if (l.kind == formats::LayerKind::kGlobalMaxPool1D) {
      std::vector<double> m(x.begin(), x.begin() + long(channels));
      for (size_t t = 1; t < steps; ++t)
        for (size_t c = 0; c < channels; ++c) m[c] = std::max(m[c], x[t * channels + c]);
      x.swap(m);
    } else {
      std::vector<double> y(l.out);
      for (size_t o = 0; o < l.out; ++o) {
        double acc = l.bias[o];
        for (size_t i = 0; i < l.in; ++i) acc += l.weights[o * l.in + i] * x[i];
        y[o] = l.relu && acc < 0 ? 0.0 : acc;
      }
      x.swap(y);
    }
  }
  return x;
}

}  // namespace trajcast::testing

#endif  // TRAJCAST_TESTS_SUPPORT_REFERENCE_CNN_H_
