#include "kernels/reference/reference.h"

namespace trajcast::internal::reference {
namespace {

float Weight(const float* w, size_t i) { return w[i]; }
float Weight(const uint16_t* w, size_t i) { return HalfToFloat(w[i]); }

// Channels in blocks of kBlock with the accumulators on the stack: the weights are read in storage
// order (channel innermost), as the SIMD sets read them.
constexpr size_t kBlock = 64;

template <typename W>
void Folded(const FoldedParams& p, const W* weights, uint32_t batch, const float* input, size_t in_stride,
            float* output, size_t out_stride) {
  const int64_t steps = p.steps, window = p.window, left = p.window_left;
  const size_t cin = p.in_channels, channels = p.out_channels;
  for (uint32_t b = 0; b < batch; ++b) {
    const float* x = input + b * in_stride;
    float* y = output + b * out_stride;
    for (size_t c0 = 0; c0 < channels; c0 += kBlock) {
      const size_t cb = channels - c0 < kBlock ? channels - c0 : kBlock;
      float acc[kBlock];
      for (int64_t t = 0; t < steps; ++t) {
        const size_t k = p.kernel_of_step[t];
        for (size_t c = 0; c < cb; ++c) acc[c] = p.bias[k * channels + c0 + c];
        const int64_t d_begin = left - t > 0 ? left - t : 0;
        const int64_t d_end = steps - t + left < window ? steps - t + left : window;
        for (int64_t d = d_begin; d < d_end; ++d) {
          const float* xr = x + static_cast<size_t>(t - left + d) * cin;
          for (size_t i = 0; i < cin; ++i) {
            const W* w = weights + ((k * static_cast<size_t>(window) + static_cast<size_t>(d)) * cin + i) * channels + c0;
            const float xs = xr[i];
            for (size_t c = 0; c < cb; ++c) acc[c] += Weight(w, c) * xs;
          }
        }
        for (size_t c = 0; c < cb; ++c) {
          if (t == 0 || acc[c] > y[c0 + c]) y[c0 + c] = acc[c];
        }
      }
    }
  }
}

}  // namespace

void FoldedF32(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
               size_t out_stride) {
  Folded(p, p.kernels, batch, input, in_stride, output, out_stride);
}

void FoldedF16(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
               size_t out_stride) {
  Folded(p, p.kernels_f16, batch, input, in_stride, output, out_stride);
}

}  // namespace trajcast::internal::reference
