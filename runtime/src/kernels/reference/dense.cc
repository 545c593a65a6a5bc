#include "kernels/reference/reference.h"

namespace trajcast::internal::reference {

uint64_t Dense(const DenseParams& p, const float* input, float* output) {
  for (uint32_t o = 0; o < p.out_features; ++o) {
    const float* w = p.weights + static_cast<uint64_t>(o) * p.in_features;
    float acc = p.bias[o];
    for (uint32_t i = 0; i < p.in_features; ++i) acc += w[i] * input[i];
    output[o] = Activate(p.activation, acc);
  }
  return static_cast<uint64_t>(p.in_features) * p.out_features;
}

}  // namespace trajcast::internal::reference
