#include "kernels/reference/reference.h"

namespace trajcast::internal::reference {
namespace {

float Weight(const float* w, size_t i) { return w[i]; }
float Weight(const uint16_t* w, size_t i) { return HalfToFloat(w[i]); }
float Weight(const int8_t* w, size_t i) { return static_cast<float>(w[i]); }
constexpr bool IsQuantised(const int8_t*) { return true; }
constexpr bool IsQuantised(const void*) { return false; }

// Channels in blocks of kBlock with the accumulators on the stack, read 16 channels (one block of
// the blocked layout) at a time: in both layouts a row's 16 channels are consecutive, plain rows
// are C apart, blocked rows 16 apart inside their block. The sums run in the same order in both.
constexpr size_t kBlock = 64;

template <WeightLayout L, typename W>
void Folded(const FoldedParams& p, const W* weights, uint32_t batch, const float* input, size_t in_stride,
            float* output, size_t out_stride) {
  const int64_t steps = p.steps, window = p.window, left = p.window_left;
  const size_t cin = p.in_channels, channels = p.out_channels;
  const bool plain = L == WeightLayout::kPlain;
  const size_t stride = plain ? channels : kLayoutBlock;
  const size_t block = FoldedStoredRows(p) * kLayoutBlock;
  for (uint32_t b = 0; b < batch; ++b) {
    const float* x = input + b * in_stride;
    float* y = output + b * out_stride;
    for (size_t c0 = 0; c0 < channels; c0 += kBlock) {
      const size_t cb = channels - c0 < kBlock ? channels - c0 : kBlock;
      float acc[kBlock];
      for (int64_t t = 0; t < steps; ++t) {
        const size_t k = p.kernel_of_step[t];
        // Int8: the integer-weight sum first, then scale and bias (kernels.h).
        for (size_t c = 0; c < cb; ++c) acc[c] = IsQuantised(weights) ? 0.0f : p.bias[k * channels + c0 + c];
        const int64_t d_begin = left - t > 0 ? left - t : 0;
        const int64_t d_end = steps - t + left < window ? steps - t + left : window;
        for (int64_t d = d_begin; d < d_end; ++d) {
          const float* xr = x + static_cast<size_t>(t - left + d) * cin;
          for (size_t i = 0; i < cin; ++i) {
            const size_t row = FoldedRow(p, k, static_cast<size_t>(d)) + i;
            const float xs = xr[i];
            for (size_t g = 0; g < cb; g += kLayoutBlock) {
              const size_t c = c0 + g;
              const W* w = weights + row * stride + (plain ? c : (c / kLayoutBlock) * block);
              const size_t gn = cb - g < kLayoutBlock ? cb - g : kLayoutBlock;
              for (size_t j = 0; j < gn; ++j) acc[g + j] += Weight(w, j) * xs;
            }
          }
        }
        if (IsQuantised(weights)) {
          for (size_t c = 0; c < cb; ++c) acc[c] = acc[c] * p.scales[k * channels + c0 + c] + p.bias[k * channels + c0 + c];
        }
        for (size_t c = 0; c < cb; ++c) {
          if (t == 0 || acc[c] > y[c0 + c]) y[c0 + c] = acc[c];
        }
      }
    }
  }
}

// Int8 in the Cortex-M7 order (kTapPairs4): the same sums in the same order as Folded above (rows
// in input order, each channel's integer-weight sum, then scale and bias), one channel at a time.
void FoldedI8TapPairs(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
                      size_t out_stride) {
  const int64_t steps = p.steps, window = p.window, left = p.window_left;
  const size_t cin = p.in_channels, channels = p.out_channels;
  for (uint32_t b = 0; b < batch; ++b) {
    const float* x = input + b * in_stride;
    float* y = output + b * out_stride;
    for (int64_t t = 0; t < steps; ++t) {
      const size_t k = p.kernel_of_step[t];
      const int64_t d_begin = left - t > 0 ? left - t : 0;
      const int64_t d_end = steps - t + left < window ? steps - t + left : window;
      for (size_t c = 0; c < channels; ++c) {
        float acc = 0.0f;
        for (int64_t d = d_begin; d < d_end; ++d) {
          const float* xr = x + static_cast<size_t>(t - left + d) * cin;
          for (size_t i = 0; i < cin; ++i) {
            const size_t row = FoldedRow(p, k, static_cast<size_t>(d)) + i;
            acc += static_cast<float>(p.kernels_i8[TapPairs4Index(FoldedStoredRows(p), row, c)]) * xr[i];
          }
        }
        const float v = acc * p.scales[k * channels + c] + p.bias[k * channels + c];
        if (t == 0 || v > y[c]) y[c] = v;
      }
    }
  }
}

}  // namespace

void FoldedF32(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
               size_t out_stride) {
  Folded<WeightLayout::kPlain>(p, p.kernels, batch, input, in_stride, output, out_stride);
}

void FoldedF16(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
               size_t out_stride) {
  Folded<WeightLayout::kPlain>(p, p.kernels_f16, batch, input, in_stride, output, out_stride);
}

void FoldedF32Blocked(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
                      size_t out_stride) {
  Folded<WeightLayout::kBlocked16>(p, p.kernels, batch, input, in_stride, output, out_stride);
}

void FoldedF16Blocked(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
                      size_t out_stride) {
  Folded<WeightLayout::kBlocked16>(p, p.kernels_f16, batch, input, in_stride, output, out_stride);
}

void FoldedI8(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
              size_t out_stride) {
  Folded<WeightLayout::kPlain>(p, p.kernels_i8, batch, input, in_stride, output, out_stride);
}

void FoldedI8Blocked(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
                     size_t out_stride) {
  Folded<WeightLayout::kBlocked16>(p, p.kernels_i8, batch, input, in_stride, output, out_stride);
}

void FoldedI8Pairs(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
                   size_t out_stride) {
  FoldedI8TapPairs(p, batch, input, in_stride, output, out_stride);
}

}  // namespace trajcast::internal::reference
