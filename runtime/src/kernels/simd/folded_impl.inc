// The folded op (FoldedConvPool) of every SIMD kernel set, in both weight layouts; included by
// simd_impl.inc (same helpers: V, kW, Load, LoadHalf, Set1, Fma, Max, Store, TRAJCAST_UNROLL).
// kW divides 16, so a vector of channels never straddles a 16-channel block of the blocked layout.
// Each channel's sum runs in the same order in both layouts, whatever the batch, so the layout
// changes where a weight is read, never the result.

inline V LoadW(const float* p) { return Load(p); }
inline V LoadW(const uint16_t* p) { return LoadHalf(p); }
inline float ScalarW(const float* p) { return *p; }
inline float ScalarW(const uint16_t* p) { return HalfToFloat(*p); }

// Where channel c's weight of row 0 is, and how far apart rows (k, d, i) are, in elements.
// Plain: rows are C wide. Blocked16: a 16-wide row inside its block of num_kernels x R x Cin rows.
template <WeightLayout L>
struct FoldedRows {
  size_t stride, block;
  explicit FoldedRows(const FoldedParams& p)
      : stride(L == WeightLayout::kPlain ? size_t{p.out_channels} : size_t{kLayoutBlock}),
        block(size_t{p.num_kernels} * p.window * p.in_channels * kLayoutBlock) {}
  size_t Col(size_t c) const { return L == WeightLayout::kPlain ? c : (c / kLayoutBlock) * block + c % kLayoutBlock; }
};

// No software prefetch: the blocked layout's 16-channel blocks are consecutive streams the hardware
// prefetchers follow (a prefetch of the next kernel's rows measured no faster, warm, on Zen 5).

// Channels [c0, c0 + NV * kW) of the folded op for every vehicle: the block's kernels (num_kernels
// x R x Cin x NV*kW floats) are read once per vehicle and stay in L1/L2 across the batch.
// CIN > 0: the input channel count known at compile time (2 = x, y or 4 = x, y, w, h, the
// counts Init accepts), so the inner loop is straight-line code; CIN = 0 reads it from p.
template <WeightLayout L, int NV, int CIN, typename Wt>
inline void FoldedBlock(const FoldedParams& p, const Wt* weights, uint32_t c0, uint32_t batch, const float* input,
                        size_t in_stride, float* output, size_t out_stride) {
  const int64_t steps = p.steps, window = p.window, left = p.window_left;
  const size_t cin = CIN > 0 ? size_t{CIN} : p.in_channels, channels = p.out_channels;
  const FoldedRows<L> rows(p);
  const size_t stride = rows.stride, per_kernel = static_cast<size_t>(window) * cin;
  const Wt* wc[NV];
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) wc[v] = weights + rows.Col(c0 + v * kW);
  for (uint32_t b = 0; b < batch; ++b) {
    const float* x = input + b * in_stride;
    V m[NV];
    TRAJCAST_UNROLL
    for (int v = 0; v < NV; ++v) m[v] = Zero();
    int64_t t = 0;
    while (t < steps) {
      const size_t k = p.kernel_of_step[t];
      const int64_t d_begin = left - t > 0 ? left - t : 0;
      const int64_t d_end = steps - t + left < window ? steps - t + left : window;
      // Two neighbouring positions with the same kernel and the whole window inside (the
      // interior) share every weight load and give the FMA units twice the independent chains.
      // Each position's sum runs in the same order as alone, so the result is the same.
      const bool pair = t + 1 < steps && p.kernel_of_step[t + 1] == k && d_begin == 0 && d_end == window &&
                        steps - (t + 1) + left >= window;
      V acc[NV], acc2[NV];
      TRAJCAST_UNROLL
      for (int v = 0; v < NV; ++v) {
        acc[v] = Load(p.bias + k * channels + c0 + v * kW);
        acc2[v] = acc[v];
      }
      if (pair) {
        for (int64_t d = 0; d < window; ++d) {
          const float* xr = x + static_cast<size_t>(t - left + d) * cin;
          const size_t row = k * per_kernel + static_cast<size_t>(d) * cin;
          for (size_t i = 0; i < cin; ++i) {
            const V xs = Set1(xr[i]), xs2 = Set1(xr[i + cin]);
            TRAJCAST_UNROLL
            for (int v = 0; v < NV; ++v) {
              const V wv = LoadW(wc[v] + (row + i) * stride);
              acc[v] = Fma(wv, xs, acc[v]);
              acc2[v] = Fma(wv, xs2, acc2[v]);
            }
          }
        }
      } else {
        for (int64_t d = d_begin; d < d_end; ++d) {
          const float* xr = x + static_cast<size_t>(t - left + d) * cin;
          const size_t row = k * per_kernel + static_cast<size_t>(d) * cin;
          for (size_t i = 0; i < cin; ++i) {
            const V xs = Set1(xr[i]);
            TRAJCAST_UNROLL
            for (int v = 0; v < NV; ++v) acc[v] = Fma(LoadW(wc[v] + (row + i) * stride), xs, acc[v]);
          }
        }
      }
      TRAJCAST_UNROLL
      for (int v = 0; v < NV; ++v) m[v] = t == 0 ? acc[v] : Max(m[v], acc[v]);
      if (pair) {
        TRAJCAST_UNROLL
        for (int v = 0; v < NV; ++v) m[v] = Max(m[v], acc2[v]);
        t += 2;
      } else {
        t += 1;
      }
    }
    TRAJCAST_UNROLL
    for (int v = 0; v < NV; ++v) Store(output + b * out_stride + c0 + v * kW, m[v]);
  }
}

// Two vehicles at once, channels [c0, c0 + NV * kW): both read each weight vector once from the
// same load (the batch's second use of the weights costs no load at all). Each vehicle's sums
// run in the same order as alone, so results do not depend on the pairing.
template <WeightLayout L, int NV, int CIN, typename Wt>
inline void FoldedPairBlock(const FoldedParams& p, const Wt* weights, uint32_t c0, const float* x0, const float* x1,
                            float* y0, float* y1) {
  const int64_t steps = p.steps, window = p.window, left = p.window_left;
  const size_t cin = CIN > 0 ? size_t{CIN} : p.in_channels, channels = p.out_channels;
  const FoldedRows<L> rows(p);
  const size_t stride = rows.stride, per_kernel = static_cast<size_t>(window) * cin;
  const Wt* wc[NV];
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) wc[v] = weights + rows.Col(c0 + v * kW);
  V m0[NV], m1[NV];
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) m0[v] = m1[v] = Zero();
  for (int64_t t = 0; t < steps; ++t) {
    const size_t k = p.kernel_of_step[t];
    const int64_t d_begin = left - t > 0 ? left - t : 0;
    const int64_t d_end = steps - t + left < window ? steps - t + left : window;
    V a0[NV], a1[NV];
    TRAJCAST_UNROLL
    for (int v = 0; v < NV; ++v) a0[v] = a1[v] = Load(p.bias + k * channels + c0 + v * kW);
    for (int64_t d = d_begin; d < d_end; ++d) {
      const size_t xrow = static_cast<size_t>(t - left + d) * cin;
      const size_t row = k * per_kernel + static_cast<size_t>(d) * cin;
      for (size_t i = 0; i < cin; ++i) {
        const V s0 = Set1(x0[xrow + i]), s1 = Set1(x1[xrow + i]);
        TRAJCAST_UNROLL
        for (int v = 0; v < NV; ++v) {
          const V wv = LoadW(wc[v] + (row + i) * stride);
          a0[v] = Fma(wv, s0, a0[v]);
          a1[v] = Fma(wv, s1, a1[v]);
        }
      }
    }
    TRAJCAST_UNROLL
    for (int v = 0; v < NV; ++v) {
      m0[v] = t == 0 ? a0[v] : Max(m0[v], a0[v]);
      m1[v] = t == 0 ? a1[v] : Max(m1[v], a1[v]);
    }
  }
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) {
    Store(y0 + c0 + v * kW, m0[v]);
    Store(y1 + c0 + v * kW, m1[v]);
  }
}

// One channel at a time (the plain layout's last C % kW channels).
template <WeightLayout L, typename Wt>
inline void FoldedTail(const FoldedParams& p, const Wt* weights, uint32_t c, uint32_t batch, const float* input,
                       size_t in_stride, float* output, size_t out_stride) {
  const int64_t steps = p.steps, window = p.window, left = p.window_left;
  const size_t cin = p.in_channels, channels = p.out_channels;
  const FoldedRows<L> rows(p);
  const Wt* wc = weights + rows.Col(c);
  for (uint32_t b = 0; b < batch; ++b) {
    const float* x = input + b * in_stride;
    float m = 0.0f;
    for (int64_t t = 0; t < steps; ++t) {
      const size_t k = p.kernel_of_step[t];
      float acc = p.bias[k * channels + c];
      const int64_t d_begin = left - t > 0 ? left - t : 0;
      const int64_t d_end = steps - t + left < window ? steps - t + left : window;
      for (int64_t d = d_begin; d < d_end; ++d) {
        const float* xr = x + static_cast<size_t>(t - left + d) * cin;
        const size_t row = (k * static_cast<size_t>(window) + static_cast<size_t>(d)) * cin;
        for (size_t i = 0; i < cin; ++i) acc += ScalarW(wc + (row + i) * rows.stride) * xr[i];
      }
      if (t == 0 || acc > m) m = acc;
    }
    output[b * out_stride + c] = m;
  }
}

// Channel blocks of 4 vectors with a compile-time input width, vehicles in pairs; returns the
// first channel left for the generic loops.
template <WeightLayout L, int CIN, typename Wt>
uint32_t FoldedWide(const FoldedParams& p, const Wt* weights, uint32_t batch, const float* input, size_t in_stride,
                    float* output, size_t out_stride) {
  uint32_t c = 0;
  for (; c + 4 * kW <= p.out_channels; c += 4 * kW) {
    uint32_t b = 0;
    for (; b + 2 <= batch; b += 2) {
      FoldedPairBlock<L, 4, CIN>(p, weights, c, input + b * in_stride, input + (b + 1) * in_stride,
                                 output + b * out_stride, output + (b + 1) * out_stride);
    }
    if (b < batch) {
      FoldedBlock<L, 4, CIN>(p, weights, c, 1, input + b * in_stride, in_stride, output + b * out_stride, out_stride);
    }
  }
  return c;
}

template <WeightLayout L, typename Wt>
void Folded(const FoldedParams& p, const Wt* weights, uint32_t batch, const float* input, size_t in_stride,
            float* output, size_t out_stride) {
  uint32_t c = 0;
  if (p.in_channels == 2) c = FoldedWide<L, 2>(p, weights, batch, input, in_stride, output, out_stride);
  if (p.in_channels == 4) c = FoldedWide<L, 4>(p, weights, batch, input, in_stride, output, out_stride);
  for (; c + 4 * kW <= p.out_channels; c += 4 * kW) {
    FoldedBlock<L, 4, 0>(p, weights, c, batch, input, in_stride, output, out_stride);
  }
  for (; c + kW <= p.out_channels; c += kW) FoldedBlock<L, 1, 0>(p, weights, c, batch, input, in_stride, output, out_stride);
  for (; c < p.out_channels; ++c) FoldedTail<L>(p, weights, c, batch, input, in_stride, output, out_stride);
}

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
