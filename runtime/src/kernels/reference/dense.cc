#include "kernels/reference/reference.h"

namespace trajcast::internal::reference {

void Dense(const DenseParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
           size_t out_stride) {
  for (uint32_t b = 0; b < batch; ++b) {
    const float* x = input + b * in_stride;
    float* y = output + b * out_stride;
    for (uint32_t o = 0; o < p.out_features; ++o) {
      const float* w = p.weights + static_cast<uint64_t>(o) * p.in_features;
      float acc = p.bias[o];
      for (uint32_t i = 0; i < p.in_features; ++i) acc += w[i] * x[i];
      y[o] = Activate(p.activation, acc);
    }
  }
}

}  // namespace trajcast::internal::reference
