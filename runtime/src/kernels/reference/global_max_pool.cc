#include "kernels/reference/reference.h"

namespace trajcast::internal::reference {

void GlobalMaxPool(const GlobalMaxPoolParams& p, const float* input, float* output) {
  const uint32_t steps = p.steps, channels = p.channels;
  for (uint32_t c = 0; c < channels; ++c) output[c] = input[c];
  for (uint32_t t = 1; t < steps; ++t) {
    const float* x = input + static_cast<uint64_t>(t) * channels;
    for (uint32_t c = 0; c < channels; ++c) {
      if (x[c] > output[c]) output[c] = x[c];  // strict: the first maximum wins on ties
    }
  }
}

}  // namespace trajcast::internal::reference
