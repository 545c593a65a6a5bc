#include "kernels/reference/reference.h"

namespace trajcast::internal::reference {

void Conv1D(const Conv1DParams& p, const float* input, float* output) {
  const int64_t steps = p.steps;
  const int64_t pad_left = (static_cast<int64_t>(p.kernel_size) - 1) / 2;
  for (int64_t t = 0; t < steps; ++t) {
    // Taps that fall on the zero padding contribute nothing, so they are skipped, not multiplied.
    const int64_t k_begin = pad_left - t > 0 ? pad_left - t : 0;
    const int64_t k_end_raw = steps - t + pad_left;
    const int64_t k_end = k_end_raw < p.kernel_size ? k_end_raw : p.kernel_size;
    float* out = output + t * p.out_channels;
    for (uint32_t o = 0; o < p.out_channels; ++o) {
      float acc = p.bias[o];
      for (int64_t k = k_begin; k < k_end; ++k) {
        const float* w = p.weights + (static_cast<int64_t>(o) * p.kernel_size + k) * p.in_channels;
        const float* x = input + (t + k - pad_left) * p.in_channels;
        for (uint32_t i = 0; i < p.in_channels; ++i) acc += w[i] * x[i];
      }
      out[o] = Activate(p.activation, acc);
    }
  }
}

}  // namespace trajcast::internal::reference
