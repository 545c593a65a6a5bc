// One source for every SIMD kernel set, included by avx2.cc, avx512.cc and neon.cc after they
// define, inside their own namespace and target region:
//   V (vector type), kW (floats per vector), Zero(), Load(p), LoadHalf(p) (kW binary16 -> V),
//   Set1(x), Fma(a, b, acc) = a * b + acc, Max(a, b), Store(p, v), HSum(v),
//   kSetName (the set's name).
// Every accumulator of a block is computed by the same instruction sequence whatever the block
// size, so a vehicle's result does not depend on how many vehicles share the call.
// The loops over a block's registers are unrolled on purpose (TRAJCAST_UNROLL): without it GCC
// -O2 keeps the accumulator arrays in memory and every FMA goes through a load and a store.
#if defined(__clang__)
#define TRAJCAST_UNROLL _Pragma("unroll")
#else
#define TRAJCAST_UNROLL _Pragma("GCC unroll 16")
#endif

// sums[j * TB + t] = sum_i w[j * w_stride + i] * x[t * x_stride + i], i < n.
template <int OB, int TB>
inline void DotBlock(const float* w, size_t w_stride, const float* x, size_t x_stride, uint32_t n,
                     float* sums) {
  V acc[OB][TB];
  TRAJCAST_UNROLL
  for (int j = 0; j < OB; ++j)
    TRAJCAST_UNROLL
    for (int t = 0; t < TB; ++t) acc[j][t] = Zero();
  uint32_t i = 0;
  for (; i + kW <= n; i += kW) {
    V xv[TB];
    TRAJCAST_UNROLL
    for (int t = 0; t < TB; ++t) xv[t] = Load(x + t * x_stride + i);
    TRAJCAST_UNROLL
    for (int j = 0; j < OB; ++j) {
      const V wv = Load(w + j * w_stride + i);
      TRAJCAST_UNROLL
      for (int t = 0; t < TB; ++t) acc[j][t] = Fma(wv, xv[t], acc[j][t]);
    }
  }
  TRAJCAST_UNROLL
  for (int j = 0; j < OB; ++j) {
    TRAJCAST_UNROLL
    for (int t = 0; t < TB; ++t) {
      float s = HSum(acc[j][t]);
      for (uint32_t r = i; r < n; ++r) s += w[j * w_stride + r] * x[t * x_stride + r];
      sums[j * TB + t] = s;
    }
  }
}

inline float Act(Activation a, float v) { return (a == Activation::kRelu && v < 0.0f) ? 0.0f : v; }

// Output rows [o, o + OB) of a conv at positions [t0, t0 + TB), all sharing the tap range.
template <int OB, int TB>
inline void ConvAt(const Conv1DParams& p, uint32_t o, int64_t t0, const float* input, float* output) {
  const int64_t steps = p.steps, k_size = p.kernel_size, pad = (k_size - 1) / 2;
  const int64_t kb = pad - t0 > 0 ? pad - t0 : 0;
  const int64_t ke_raw = steps - (t0 + TB - 1) + pad;
  const int64_t ke = ke_raw < k_size ? ke_raw : k_size;
  float sums[OB * TB];
  if (ke > kb) {
    const size_t cin = p.in_channels;
    DotBlock<OB, TB>(p.weights + (o * static_cast<size_t>(k_size) + static_cast<size_t>(kb)) * cin,
                     static_cast<size_t>(k_size) * cin, input + static_cast<size_t>(t0 + kb - pad) * cin, cin,
                     static_cast<uint32_t>(static_cast<size_t>(ke - kb) * cin), sums);
  } else {
    TRAJCAST_UNROLL
    for (int q = 0; q < OB * TB; ++q) sums[q] = 0.0f;
  }
  TRAJCAST_UNROLL
  for (int j = 0; j < OB; ++j)
    TRAJCAST_UNROLL
    for (int t = 0; t < TB; ++t) {
      output[static_cast<size_t>(t0 + t) * p.out_channels + o + j] = Act(p.activation, sums[j * TB + t] + p.bias[o + j]);
    }
}

template <int OB>
inline void ConvRows(const Conv1DParams& p, uint32_t o, const float* input, float* output) {
  const int64_t steps = p.steps, k_size = p.kernel_size, pad = (k_size - 1) / 2;
  // Positions whose taps all land inside the sequence share one tap range: blocks of 4.
  int64_t lo = pad < steps ? pad : steps;
  int64_t hi = steps - (k_size - 1 - pad);
  if (hi < lo) hi = lo;
  for (int64_t t = 0; t < lo; ++t) ConvAt<OB, 1>(p, o, t, input, output);
  int64_t t = lo;
  for (; t + 4 <= hi; t += 4) ConvAt<OB, 4>(p, o, t, input, output);
  // The rest of the interior as one block overlapping the last (recomputed positions get the
  // same values: the writes are idempotent), when the interior holds a block at all.
  if (t < hi && hi - lo >= 4) {
    ConvAt<OB, 4>(p, o, hi - 4, input, output);
    t = hi;
  }
  for (; t < steps; ++t) ConvAt<OB, 1>(p, o, t, input, output);
}

void Conv1D(const Conv1DParams& p, const float* input, float* output) {
  // Output rows outermost: a block's weights (4 x K x Cin floats) stay in cache over all positions.
  uint32_t o = 0;
  for (; o + 4 <= p.out_channels; o += 4) ConvRows<4>(p, o, input, output);
  for (; o < p.out_channels; ++o) ConvRows<1>(p, o, input, output);
}

template <int OB>
inline void DenseRows(const DenseParams& p, uint32_t o, uint32_t batch, const float* input, size_t in_stride,
                      float* output, size_t out_stride) {
  const float* w = p.weights + static_cast<size_t>(o) * p.in_features;
  uint32_t b = 0;
  float sums[OB * 4];
  for (; b + 4 <= batch; b += 4) {
    DotBlock<OB, 4>(w, p.in_features, input + b * in_stride, in_stride, p.in_features, sums);
    TRAJCAST_UNROLL
    for (int j = 0; j < OB; ++j)
      for (int t = 0; t < 4; ++t) output[(b + t) * out_stride + o + j] = Act(p.activation, sums[j * 4 + t] + p.bias[o + j]);
  }
  for (; b < batch; ++b) {
    DotBlock<OB, 1>(w, p.in_features, input + b * in_stride, in_stride, p.in_features, sums);
    TRAJCAST_UNROLL
    for (int j = 0; j < OB; ++j) output[b * out_stride + o + j] = Act(p.activation, sums[j] + p.bias[o + j]);
  }
}

void Dense(const DenseParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
           size_t out_stride) {
  uint32_t o = 0;
  for (; o + 4 <= p.out_features; o += 4) DenseRows<4>(p, o, batch, input, in_stride, output, out_stride);
  for (; o < p.out_features; ++o) DenseRows<1>(p, o, batch, input, in_stride, output, out_stride);
}

void GlobalMaxPool(uint32_t steps, uint32_t channels, const float* input, float* output) {
  uint32_t c = 0;
  for (; c + kW <= channels; c += kW) {
    V m = Load(input + c);
    for (uint32_t t = 1; t < steps; ++t) m = Max(m, Load(input + static_cast<size_t>(t) * channels + c));
    Store(output + c, m);
  }
  for (; c < channels; ++c) {
    float m = input[c];
    for (uint32_t t = 1; t < steps; ++t) {
      const float v = input[static_cast<size_t>(t) * channels + c];
      if (v > m) m = v;
    }
    output[c] = m;
  }
}

inline V LoadW(const float* p) { return Load(p); }
inline V LoadW(const uint16_t* p) { return LoadHalf(p); }
inline float ScalarW(const float* p) { return *p; }
inline float ScalarW(const uint16_t* p) { return HalfToFloat(*p); }

// Channels [c0, c0 + NV * kW) of the folded op for every vehicle: the block's kernels (num_kernels
// x R x Cin x NV*kW floats) are read once per vehicle and stay in L1/L2 across the batch.
// CIN > 0: the input channel count known at compile time (2, what Init verifies), so the inner
// loop is straight-line code; CIN = 0 reads it from p.
template <int NV, int CIN, typename Wt>
inline void FoldedBlock(const FoldedParams& p, const Wt* weights, uint32_t c0, uint32_t batch, const float* input,
                        size_t in_stride, float* output, size_t out_stride) {
  const int64_t steps = p.steps, window = p.window, left = p.window_left;
  const size_t cin = CIN > 0 ? size_t{CIN} : p.in_channels, channels = p.out_channels;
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
          const Wt* wr = weights + (k * static_cast<size_t>(window) + static_cast<size_t>(d)) * cin * channels + c0;
          for (size_t i = 0; i < cin; ++i) {
            const V xs = Set1(xr[i]), xs2 = Set1(xr[i + cin]);
            TRAJCAST_UNROLL
            for (int v = 0; v < NV; ++v) {
              const V wv = LoadW(wr + i * channels + v * kW);
              acc[v] = Fma(wv, xs, acc[v]);
              acc2[v] = Fma(wv, xs2, acc2[v]);
            }
          }
        }
      } else {
        for (int64_t d = d_begin; d < d_end; ++d) {
          const float* xr = x + static_cast<size_t>(t - left + d) * cin;
          const Wt* wr = weights + (k * static_cast<size_t>(window) + static_cast<size_t>(d)) * cin * channels + c0;
          for (size_t i = 0; i < cin; ++i) {
            const V xs = Set1(xr[i]);
            TRAJCAST_UNROLL
            for (int v = 0; v < NV; ++v) acc[v] = Fma(LoadW(wr + i * channels + v * kW), xs, acc[v]);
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
template <int NV, int CIN, typename Wt>
inline void FoldedPairBlock(const FoldedParams& p, const Wt* weights, uint32_t c0, const float* x0, const float* x1,
                            float* y0, float* y1) {
  const int64_t steps = p.steps, window = p.window, left = p.window_left;
  const size_t cin = CIN > 0 ? size_t{CIN} : p.in_channels, channels = p.out_channels;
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
      const size_t row = static_cast<size_t>(t - left + d) * cin;
      const Wt* wr = weights + (k * static_cast<size_t>(window) + static_cast<size_t>(d)) * cin * channels + c0;
      for (size_t i = 0; i < cin; ++i) {
        const V s0 = Set1(x0[row + i]), s1 = Set1(x1[row + i]);
        TRAJCAST_UNROLL
        for (int v = 0; v < NV; ++v) {
          const V wv = LoadW(wr + i * channels + v * kW);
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

template <typename Wt>
inline void FoldedTail(const FoldedParams& p, const Wt* weights, uint32_t c, uint32_t batch, const float* input,
                       size_t in_stride, float* output, size_t out_stride) {
  const int64_t steps = p.steps, window = p.window, left = p.window_left;
  const size_t cin = p.in_channels, channels = p.out_channels;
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
        const Wt* wr = weights + (k * static_cast<size_t>(window) + static_cast<size_t>(d)) * cin * channels + c;
        for (size_t i = 0; i < cin; ++i) acc += ScalarW(wr + i * channels) * xr[i];
      }
      if (t == 0 || acc > m) m = acc;
    }
    output[b * out_stride + c] = m;
  }
}

template <typename Wt>
void Folded(const FoldedParams& p, const Wt* weights, uint32_t batch, const float* input, size_t in_stride,
            float* output, size_t out_stride) {
  uint32_t c = 0;
  if (p.in_channels == 2) {
    for (; c + 4 * kW <= p.out_channels; c += 4 * kW) {
      uint32_t b = 0;
      for (; b + 2 <= batch; b += 2) {
        FoldedPairBlock<4, 2>(p, weights, c, input + b * in_stride, input + (b + 1) * in_stride,
                              output + b * out_stride, output + (b + 1) * out_stride);
      }
      if (b < batch) FoldedBlock<4, 2>(p, weights, c, 1, input + b * in_stride, in_stride, output + b * out_stride, out_stride);
    }
  }
  for (; c + 4 * kW <= p.out_channels; c += 4 * kW) {
    FoldedBlock<4, 0>(p, weights, c, batch, input, in_stride, output, out_stride);
  }
  for (; c + kW <= p.out_channels; c += kW) FoldedBlock<1, 0>(p, weights, c, batch, input, in_stride, output, out_stride);
  for (; c < p.out_channels; ++c) FoldedTail(p, weights, c, batch, input, in_stride, output, out_stride);
}

void FoldedF32(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
               size_t out_stride) {
  Folded(p, p.kernels, batch, input, in_stride, output, out_stride);
}

void FoldedF16(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
               size_t out_stride) {
  Folded(p, p.kernels_f16, batch, input, in_stride, output, out_stride);
}
