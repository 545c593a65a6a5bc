// The folded op (FoldedConvPool) of every SIMD kernel set, in both weight layouts; included by
// simd_impl.inc (same helpers: V, kW, LoadW, ScalarW, Set1, Fma, Max, Store, TRAJCAST_UNROLL).
// kW divides 16, so a vector of channels never straddles a 16-channel block of the blocked layout.
// Each channel's sum runs in the same order in both layouts, whatever the batch, and the maximum
// over positions folds in one order (FoldOrder) on every path, so neither the layout nor the
// grouping of positions and vehicles changes a result.
// long: the four block shapes (one vehicle, edge pairs, two and four vehicles) share their helpers
// here, inside each set's target region; split across files they would need the target pragmas and
// the helper set repeated in each.

// Where a position's sum starts and how it ends, for channels at offset off = k * C + c of the
// bias: fp32 and fp16 weights start from the bias; int8 weights sum q * x from zero, then one FMA
// applies the channel's scale and adds the bias (kernels.h).
template <typename Wt>
constexpr bool kQuantisedWeights = false;
template <>
constexpr bool kQuantisedWeights<int8_t> = true;
template <typename Wt>
inline V SumStart(const FoldedParams& p, size_t off) {
  if constexpr (kQuantisedWeights<Wt>) {
    (void)p, (void)off;
    return Zero();
  } else {
    return Load(p.bias + off);
  }
}
template <typename Wt>
inline V SumEnd(const FoldedParams& p, size_t off, V acc) {
  if constexpr (kQuantisedWeights<Wt>) {
    return Fma(acc, Load(p.scales + off), Load(p.bias + off));
  } else {
    (void)p, (void)off;
    return acc;
  }
}

// Positions computed together in the interior (same kernel, whole window inside): each weight
// vector loaded (and, for fp16, converted) once feeds kGroup x NV independent FMA chains. AVX2 has
// 16 vector registers (2 positions x 4 accumulators + 4 maxima + broadcasts fit), AVX-512 and NEON 32.
constexpr int kGroup = kW == 8 ? 2 : 4;
constexpr int kPairGroup = kW == 8 ? 1 : 2;  // the same for two vehicles at once

// Where channel c's weight of row 0 is, and how far apart rows (k, d, i) are, in elements.
// Plain: rows are C wide. Blocked16: a 16-wide row inside its block of FoldedStoredRows(p) rows.
template <WeightLayout L>
struct FoldedRows {
  size_t stride, block;
  explicit FoldedRows(const FoldedParams& p)
      : stride(L == WeightLayout::kPlain ? size_t{p.out_channels} : size_t{kLayoutBlock}),
        block(FoldedStoredRows(p) * kLayoutBlock) {}
  size_t Col(size_t c) const { return L == WeightLayout::kPlain ? c : (c / kLayoutBlock) * block + c % kLayoutBlock; }
};

// The taps [begin, end) of position t that fall inside the sequence.
struct Taps {
  int64_t begin, end;
};
inline Taps TapsOf(const FoldedParams& p, int64_t t) {
  const int64_t steps = p.steps, window = p.window, left = p.window_left;
  return {left - t > 0 ? left - t : 0, steps - t + left < window ? steps - t + left : window};
}
inline bool FullWindow(const FoldedParams& p, int64_t t) {
  const Taps r = TapsOf(p, t);
  return r.begin == 0 && r.end == int64_t{p.window};
}

// The order the maximum over positions folds in. When the e leading positions cut by the start of
// the sequence and the e trailing ones cut by its end pair up tap count for tap count (the paper
// model: 7 and 7 edge kernels of 8..14 taps), the order is 0, T-1, 1, T-2, ..., e-1, T-e, then
// e .. T-1-e ascending, so each edge pair runs as two interleaved FMA streams of one length;
// otherwise (e = 0) it is 0 .. T-1.
struct FoldOrder {
  int64_t steps, edges;
  explicit FoldOrder(const FoldedParams& p) : steps(p.steps), edges(0) {
    int64_t lead = 0, trail = 0;
    while (lead < steps && !FullWindow(p, lead)) ++lead;
    while (trail < steps - lead && !FullWindow(p, steps - 1 - trail)) ++trail;
    if (lead == steps || lead != trail) return;
    for (int64_t i = 0; i < lead; ++i) {
      const Taps a = TapsOf(p, i), b = TapsOf(p, steps - 1 - i);
      if (a.end - a.begin != b.end - b.begin) return;
    }
    edges = lead;
  }
  int64_t At(int64_t j) const { return j < 2 * edges ? (j % 2 == 0 ? j / 2 : steps - 1 - j / 2) : j - edges; }
};

// Software prefetch: the edge kernels' rows (1.26 MB fp32 for the paper model, more than the 1 MB
// L2 of the Zen 5 this was measured on; 0.63 MB fp16) are each read once per forecast in short runs
// of 16 to 28 rows. While an edge pair runs, the next pair's rows (after the last pair, the interior
// kernel's) are prefetched non-temporally (locality 0), so they do not push the interior kernel and
// the dense weights out of L2. Measured warm in bench/runtime on that Zen 5: fp32 median about 40 ->
// 28 us against the same code without it; fp16 about 2 % faster. A plain prefetch (locality 3)
// measured no faster. The int8 rows (0.35 MB read per forecast) stay in L2, where prefetches only
// take load slots: the int8 op alone measured 12.9 us with them, 10.4 us without, so int8 skips them.
template <typename Wt>
constexpr bool kPrefetchEdges = !kQuantisedWeights<Wt>;

// acc[q][v] = bias + the sums (int8: bias + scale x the sums) of P positions t0 .. t0+P-1 that
// share kernel k and tap range [d0, d0 + n): x points at position t0's first tap input, row at its
// first weight row (k, d0, 0). Each position's sum runs tap by tap, channel by channel, as for one
// position alone.
template <int NV, int P, int CIN, typename Wt>
TRAJCAST_ALWAYS_INLINE void GroupSums(const FoldedParams& p, const Wt* const* wc, size_t stride, size_t row,
                                      int64_t n, size_t cin_rt, const float* x, size_t off, V (&acc)[P][NV]) {
  const size_t cin = CIN > 0 ? size_t{CIN} : cin_rt;
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) {
    const V b = SumStart<Wt>(p, off + v * kW);
    TRAJCAST_UNROLL
    for (int q = 0; q < P; ++q) acc[q][v] = b;
  }
  for (int64_t d = 0; d < n; ++d) {
    const float* xr = x + static_cast<size_t>(d) * cin;
    const size_t r = row + static_cast<size_t>(d) * cin;
    for (size_t i = 0; i < cin; ++i) {
      V xs[P];
      TRAJCAST_UNROLL
      for (int q = 0; q < P; ++q) xs[q] = Set1(xr[q * cin + i]);
      TRAJCAST_UNROLL
      for (int v = 0; v < NV; ++v) {
        const V wv = LoadW(wc[v] + (r + i) * stride);
        TRAJCAST_UNROLL
        for (int q = 0; q < P; ++q) acc[q][v] = Fma(wv, xs[q], acc[q][v]);
      }
    }
  }
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) {
    TRAJCAST_UNROLL
    for (int q = 0; q < P; ++q) acc[q][v] = SumEnd<Wt>(p, off + v * kW, acc[q][v]);
  }
}

// Two positions with different kernels and the same number of taps n (an edge pair): their sums
// interleaved, 2 x NV independent chains instead of NV. pf (or null): prefetch rows pf_a and pf_b
// onward, pf_rows of each, from the same channel columns (in-bounds rows only).
template <int NV, int CIN, typename Wt>
TRAJCAST_ALWAYS_INLINE void EdgePairSums(const FoldedParams& p, const Wt* const* wc, size_t stride, size_t row_a,
                                         size_t row_b, int64_t n, size_t cin_rt, const float* xa, const float* xb,
                                         size_t off_a, size_t off_b, V (&a)[NV], V (&b)[NV], const Wt* const* pf,
                                         size_t pf_a, size_t pf_b, size_t pf_rows) {
  const size_t cin = CIN > 0 ? size_t{CIN} : cin_rt;
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) {
    a[v] = SumStart<Wt>(p, off_a + v * kW);
    b[v] = SumStart<Wt>(p, off_b + v * kW);
  }
  const size_t rows_n = static_cast<size_t>(n) * cin;
  for (size_t s = 0; s < rows_n; ++s) {
    if (pf != nullptr && s < pf_rows) {
      TRAJCAST_UNROLL
      for (int v = 0; v < NV; ++v) {
        __builtin_prefetch(pf[v] + (pf_a + s) * stride, 0, 0);
        __builtin_prefetch(pf[v] + (pf_b + s) * stride, 0, 0);
      }
    }
    const V xsa = Set1(xa[s]), xsb = Set1(xb[s]);
    TRAJCAST_UNROLL
    for (int v = 0; v < NV; ++v) {
      a[v] = Fma(LoadW(wc[v] + (row_a + s) * stride), xsa, a[v]);
      b[v] = Fma(LoadW(wc[v] + (row_b + s) * stride), xsb, b[v]);
    }
  }
  if (pf != nullptr) {
    for (size_t s = rows_n; s < pf_rows; ++s) {
      TRAJCAST_UNROLL
      for (int v = 0; v < NV; ++v) {
        __builtin_prefetch(pf[v] + (pf_a + s) * stride, 0, 0);
        __builtin_prefetch(pf[v] + (pf_b + s) * stride, 0, 0);
      }
    }
  }
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) {
    a[v] = SumEnd<Wt>(p, off_a + v * kW, a[v]);
    b[v] = SumEnd<Wt>(p, off_b + v * kW, b[v]);
  }
}

template <int NV>
inline void FoldMax(V (&m)[NV], const V (&a)[NV], bool first) {
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) m[v] = first ? a[v] : Max(m[v], a[v]);
}

// Interior positions t .. t+g-1 (g <= P, same kernel, whole window) folded into m.
template <int NV, int P, int CIN, typename Wt>
inline void InteriorGroup(const FoldedParams& p, const Wt* const* wc, size_t stride, int64_t t, int g, const float* x,
                          uint32_t c0, V (&m)[NV], bool first) {
  if (g < P) {
    if constexpr (P > 1) InteriorGroup<NV, P - 1, CIN>(p, wc, stride, t, g, x, c0, m, first);
    return;
  }
  const size_t cin = CIN > 0 ? size_t{CIN} : p.in_channels;
  const size_t k = p.kernel_of_step[t];
  V acc[P][NV];
  GroupSums<NV, P, CIN>(p, wc, stride, FoldedRow(p, k, 0), p.window, cin,
                        x + static_cast<size_t>(t - p.window_left) * cin, k * p.out_channels + c0, acc);
  TRAJCAST_UNROLL
  for (int q = 0; q < P; ++q) FoldMax(m, acc[q], first && q == 0);
}

// Channels [c0, c0 + NV * kW) of the folded op for every vehicle: the block's kernels (num_kernels
// x R x Cin x NV*kW floats) are read once per vehicle and stay in L1/L2 across the batch.
// CIN > 0: the input channel count known at compile time (2 = x, y or 4 = x, y, w, h, the
// counts Init accepts), so the inner loop is straight-line code; CIN = 0 reads it from p.
template <WeightLayout L, int NV, int CIN, typename Wt>
inline void FoldedBlock(const FoldedParams& p, const FoldOrder& order, const Wt* weights, uint32_t c0, uint32_t batch,
                        const float* input, size_t in_stride, float* output, size_t out_stride) {
  const int64_t steps = p.steps, left = p.window_left;
  const size_t cin = CIN > 0 ? size_t{CIN} : p.in_channels, channels = p.out_channels;
  const FoldedRows<L> rows(p);
  const size_t stride = rows.stride, per_kernel = size_t{p.window} * cin;
  const Wt* wc[NV];
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) wc[v] = weights + rows.Col(c0 + v * kW);
  for (uint32_t b = 0; b < batch; ++b) {
    const float* x = input + b * in_stride;
    V m[NV];
    TRAJCAST_UNROLL
    for (int v = 0; v < NV; ++v) m[v] = Zero();  // every path below sets it at the first position
    for (int64_t i = 0; i < order.edges; ++i) {
      const int64_t ta = i, tb = steps - 1 - i;
      const size_t ka = p.kernel_of_step[ta], kb = p.kernel_of_step[tb];
      const Taps ra = TapsOf(p, ta), rb = TapsOf(p, tb);
      V a[NV], bb[NV];
      // Prefetch the next pair's rows (or the interior kernel's, after the last pair).
      size_t pf_a, pf_b, pf_rows;
      if (i + 1 < order.edges) {
        pf_a = FoldedRow(p, p.kernel_of_step[i + 1], static_cast<size_t>(TapsOf(p, i + 1).begin));
        pf_b = FoldedRow(p, p.kernel_of_step[steps - 2 - i], static_cast<size_t>(TapsOf(p, steps - 2 - i).begin));
        pf_rows = static_cast<size_t>(TapsOf(p, i + 1).end - TapsOf(p, i + 1).begin) * cin;
      } else {
        pf_rows = (per_kernel + 1) / 2;  // two halves that cover the kernel's rows
        pf_a = FoldedRow(p, p.kernel_of_step[order.edges], 0);  // a whole-window position: all taps stored
        pf_b = pf_a + per_kernel - pf_rows;
      }
      EdgePairSums<NV, CIN>(p, wc, stride, FoldedRow(p, ka, static_cast<size_t>(ra.begin)),
                            FoldedRow(p, kb, static_cast<size_t>(rb.begin)), ra.end - ra.begin, cin,
                            x + static_cast<size_t>(ta - left + ra.begin) * cin,
                            x + static_cast<size_t>(tb - left + rb.begin) * cin, ka * channels + c0, kb * channels + c0,
                            a, bb, kPrefetchEdges<Wt> ? wc : nullptr, pf_a, pf_b, pf_rows);
      FoldMax(m, a, i == 0);
      FoldMax(m, bb, false);
    }
    int64_t t = order.edges;
    const int64_t end = steps - order.edges;
    while (t < end) {
      const size_t k = p.kernel_of_step[t];
      const bool first = t == order.edges && order.edges == 0;
      if (!FullWindow(p, t)) {  // only without the edge-pair order (short sequences, odd windows)
        const Taps r = TapsOf(p, t);
        V acc[1][NV];
        GroupSums<NV, 1, CIN>(p, wc, stride, FoldedRow(p, k, static_cast<size_t>(r.begin)), r.end - r.begin, cin,
                              x + static_cast<size_t>(t - left + r.begin) * cin, k * channels + c0, acc);
        FoldMax(m, acc[0], first);
        ++t;
        continue;
      }
      int g = 1;
      while (g < kGroup && t + g < end && p.kernel_of_step[t + g] == k && FullWindow(p, t + g)) ++g;
      InteriorGroup<NV, kGroup, CIN>(p, wc, stride, t, g, x, c0, m, first);
      t += g;
    }
    TRAJCAST_UNROLL
    for (int v = 0; v < NV; ++v) Store(output + b * out_stride + c0 + v * kW, m[v]);
  }
}

// Two vehicles at once, channels [c0, c0 + NV * kW): both read each weight vector once from the
// same load (the batch's second use of the weights costs no load at all). Each vehicle's sums
// run in the same order as alone and fold in FoldOrder, so results do not depend on the pairing.
// long: one register block; its accumulators and maxima must live in registers across the loops
template <WeightLayout L, int NV, int CIN, typename Wt>
inline void FoldedPairBlock(const FoldedParams& p, const FoldOrder& order, const Wt* weights, uint32_t c0,
                            const float* x0, const float* x1, float* y0, float* y1) {
  const int64_t steps = p.steps, left = p.window_left;
  const size_t cin = CIN > 0 ? size_t{CIN} : p.in_channels, channels = p.out_channels;
  const FoldedRows<L> rows(p);
  const size_t stride = rows.stride;
  const Wt* wc[NV];
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) wc[v] = weights + rows.Col(c0 + v * kW);
  V m0[NV], m1[NV];
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) m0[v] = m1[v] = Zero();
  for (int64_t j = 0; j < steps; ++j) {
    const int64_t t = order.At(j);
    const size_t k = p.kernel_of_step[t];
    const Taps r = TapsOf(p, t);
    // Two interior positions (next in the order, same kernel, whole windows) for both vehicles:
    // each weight vector feeds 4 FMAs. Not on AVX2 (16 registers).
    if (kPairGroup > 1 && j + 1 < steps && j >= 2 * order.edges && order.At(j + 1) == t + 1 &&
        p.kernel_of_step[t + 1] == k && FullWindow(p, t) && FullWindow(p, t + 1)) {
      V a0[NV], a1[NV], b0[NV], b1[NV];
      TRAJCAST_UNROLL
      for (int v = 0; v < NV; ++v) a0[v] = a1[v] = b0[v] = b1[v] = SumStart<Wt>(p, k * channels + c0 + v * kW);
      const size_t window = p.window, row0 = FoldedRow(p, k, 0);
      for (size_t d = 0; d < window; ++d) {
        const size_t xrow = static_cast<size_t>(t - left + static_cast<int64_t>(d)) * cin;
        const size_t row = row0 + d * cin;
        for (size_t i = 0; i < cin; ++i) {
          const V s0 = Set1(x0[xrow + i]), s1 = Set1(x1[xrow + i]);
          const V u0 = Set1(x0[xrow + cin + i]), u1 = Set1(x1[xrow + cin + i]);
          TRAJCAST_UNROLL
          for (int v = 0; v < NV; ++v) {
            const V wv = LoadW(wc[v] + (row + i) * stride);
            a0[v] = Fma(wv, s0, a0[v]);
            a1[v] = Fma(wv, s1, a1[v]);
            b0[v] = Fma(wv, u0, b0[v]);
            b1[v] = Fma(wv, u1, b1[v]);
          }
        }
      }
      TRAJCAST_UNROLL
      for (int v = 0; v < NV; ++v) {
        const size_t off = k * channels + c0 + v * kW;
        a0[v] = SumEnd<Wt>(p, off, a0[v]);
        a1[v] = SumEnd<Wt>(p, off, a1[v]);
        b0[v] = SumEnd<Wt>(p, off, b0[v]);
        b1[v] = SumEnd<Wt>(p, off, b1[v]);
      }
      FoldMax(m0, a0, j == 0);
      FoldMax(m1, a1, j == 0);
      FoldMax(m0, b0, false);
      FoldMax(m1, b1, false);
      ++j;
      continue;
    }
    V a0[NV], a1[NV];
    TRAJCAST_UNROLL
    for (int v = 0; v < NV; ++v) a0[v] = a1[v] = SumStart<Wt>(p, k * channels + c0 + v * kW);
    const size_t row_begin = FoldedRow(p, k, static_cast<size_t>(r.begin));
    for (int64_t d = r.begin; d < r.end; ++d) {
      const size_t xrow = static_cast<size_t>(t - left + d) * cin;
      const size_t row = row_begin + static_cast<size_t>(d - r.begin) * cin;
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
      a0[v] = SumEnd<Wt>(p, k * channels + c0 + v * kW, a0[v]);
      a1[v] = SumEnd<Wt>(p, k * channels + c0 + v * kW, a1[v]);
    }
    FoldMax(m0, a0, j == 0);
    FoldMax(m1, a1, j == 0);
  }
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) {
    Store(y0 + c0 + v * kW, m0[v]);
    Store(y1 + c0 + v * kW, m1[v]);
  }
}

// Four vehicles at once, channels [c0, c0 + NV * kW): each weight vector loaded (and, for fp16 and
// int8, converted) once feeds the four vehicles' FMA chains, which halves the conversions per
// vehicle against the pair block where the conversion is the bound (int8 and fp16 weights that stay
// in L2). NV = 2 on AVX-512 and NEON (8 accumulators, 8 maxima, 4 broadcasts), 1 on AVX2. Each
// vehicle's sums run in the same order as alone and fold in FoldOrder, so results do not change.
constexpr int kQuadVectors = kW == 8 ? 1 : 2;
// long: one register block (as the pair block); a helper out of line spilled the accumulators
template <WeightLayout L, int NV, int CIN, typename Wt>
inline void FoldedQuadBlock(const FoldedParams& p, const FoldOrder& order, const Wt* weights, uint32_t c0,
                            const float* const (&x)[4], float* const (&y)[4]) {
  const int64_t steps = p.steps, left = p.window_left;
  const size_t cin = CIN > 0 ? size_t{CIN} : p.in_channels, channels = p.out_channels;
  const FoldedRows<L> rows(p);
  const size_t stride = rows.stride;
  const Wt* wc[NV];
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) wc[v] = weights + rows.Col(c0 + v * kW);
  V m[4][NV];
  TRAJCAST_UNROLL
  for (int b = 0; b < 4; ++b)
    TRAJCAST_UNROLL
    for (int v = 0; v < NV; ++v) m[b][v] = Zero();
  for (int64_t j = 0; j < steps; ++j) {
    const int64_t t = order.At(j);
    const size_t k = p.kernel_of_step[t];
    const Taps r = TapsOf(p, t);
    // An edge pair (j even, FoldOrder: t = i and T-1-i, the same number of taps): two kernels'
    // rows interleaved, 16 FMA chains instead of 8, which the FMA latency needs. Not on AVX2.
    if (kPairGroup > 1 && j < 2 * order.edges) {
      const int64_t tb = order.At(j + 1);
      const size_t kb = p.kernel_of_step[tb];
      const Taps rb = TapsOf(p, tb);
      V a[4][NV], u[4][NV];
      TRAJCAST_UNROLL
      for (int v = 0; v < NV; ++v) {
        const V sa = SumStart<Wt>(p, k * channels + c0 + v * kW), sb = SumStart<Wt>(p, kb * channels + c0 + v * kW);
        TRAJCAST_UNROLL
        for (int b = 0; b < 4; ++b) a[b][v] = sa, u[b][v] = sb;
      }
      const size_t rows_n = static_cast<size_t>(r.end - r.begin) * cin;
      const size_t row_a = FoldedRow(p, k, static_cast<size_t>(r.begin));
      const size_t row_b = FoldedRow(p, kb, static_cast<size_t>(rb.begin));
      const size_t xa = static_cast<size_t>(t - left + r.begin) * cin, xb = static_cast<size_t>(tb - left + rb.begin) * cin;
      for (size_t s = 0; s < rows_n; ++s) {
        TRAJCAST_UNROLL
        for (int v = 0; v < NV; ++v) {
          const V wa = LoadW(wc[v] + (row_a + s) * stride), wb = LoadW(wc[v] + (row_b + s) * stride);
          TRAJCAST_UNROLL
          for (int b = 0; b < 4; ++b) {
            a[b][v] = Fma(wa, Set1(x[b][xa + s]), a[b][v]);
            u[b][v] = Fma(wb, Set1(x[b][xb + s]), u[b][v]);
          }
        }
      }
      TRAJCAST_UNROLL
      for (int b = 0; b < 4; ++b) {
        TRAJCAST_UNROLL
        for (int v = 0; v < NV; ++v) {
          a[b][v] = SumEnd<Wt>(p, k * channels + c0 + v * kW, a[b][v]);
          u[b][v] = SumEnd<Wt>(p, kb * channels + c0 + v * kW, u[b][v]);
        }
        FoldMax(m[b], a[b], j == 0);
        FoldMax(m[b], u[b], false);
      }
      ++j;
      continue;
    }
    // Two interior positions (next in the order, same kernel, whole windows): 16 FMA chains per
    // weight vector instead of 8. Not on AVX2 (16 registers).
    if (kPairGroup > 1 && j + 1 < steps && j >= 2 * order.edges && order.At(j + 1) == t + 1 &&
        p.kernel_of_step[t + 1] == k && FullWindow(p, t) && FullWindow(p, t + 1)) {
      V a[4][NV], u[4][NV];
      TRAJCAST_UNROLL
      for (int v = 0; v < NV; ++v) {
        const V s = SumStart<Wt>(p, k * channels + c0 + v * kW);
        TRAJCAST_UNROLL
        for (int b = 0; b < 4; ++b) a[b][v] = u[b][v] = s;
      }
      const size_t window = p.window, row0 = FoldedRow(p, k, 0);
      for (size_t d = 0; d < window; ++d) {
        const size_t xrow = static_cast<size_t>(t - left + static_cast<int64_t>(d)) * cin;
        const size_t row = row0 + d * cin;
        for (size_t i = 0; i < cin; ++i) {
          TRAJCAST_UNROLL
          for (int v = 0; v < NV; ++v) {
            const V wv = LoadW(wc[v] + (row + i) * stride);
            TRAJCAST_UNROLL
            for (int b = 0; b < 4; ++b) {
              a[b][v] = Fma(wv, Set1(x[b][xrow + i]), a[b][v]);
              u[b][v] = Fma(wv, Set1(x[b][xrow + cin + i]), u[b][v]);
            }
          }
        }
      }
      TRAJCAST_UNROLL
      for (int b = 0; b < 4; ++b) {
        TRAJCAST_UNROLL
        for (int v = 0; v < NV; ++v) {
          a[b][v] = SumEnd<Wt>(p, k * channels + c0 + v * kW, a[b][v]);
          u[b][v] = SumEnd<Wt>(p, k * channels + c0 + v * kW, u[b][v]);
        }
        FoldMax(m[b], a[b], j == 0);
        FoldMax(m[b], u[b], false);
      }
      ++j;
      continue;
    }
    V a[4][NV];
    TRAJCAST_UNROLL
    for (int v = 0; v < NV; ++v) {
      const V s = SumStart<Wt>(p, k * channels + c0 + v * kW);
      TRAJCAST_UNROLL
      for (int b = 0; b < 4; ++b) a[b][v] = s;
    }
    const size_t row_begin = FoldedRow(p, k, static_cast<size_t>(r.begin));
    for (int64_t d = r.begin; d < r.end; ++d) {
      const size_t xrow = static_cast<size_t>(t - left + d) * cin;
      const size_t row = row_begin + static_cast<size_t>(d - r.begin) * cin;
      for (size_t i = 0; i < cin; ++i) {
        V s[4];
        TRAJCAST_UNROLL
        for (int b = 0; b < 4; ++b) s[b] = Set1(x[b][xrow + i]);
        TRAJCAST_UNROLL
        for (int v = 0; v < NV; ++v) {
          const V wv = LoadW(wc[v] + (row + i) * stride);
          TRAJCAST_UNROLL
          for (int b = 0; b < 4; ++b) a[b][v] = Fma(wv, s[b], a[b][v]);
        }
      }
    }
    TRAJCAST_UNROLL
    for (int b = 0; b < 4; ++b) {
      TRAJCAST_UNROLL
      for (int v = 0; v < NV; ++v) a[b][v] = SumEnd<Wt>(p, k * channels + c0 + v * kW, a[b][v]);
      FoldMax(m[b], a[b], j == 0);
    }
  }
  TRAJCAST_UNROLL
  for (int b = 0; b < 4; ++b)
    TRAJCAST_UNROLL
    for (int v = 0; v < NV; ++v) Store(y[b] + c0 + v * kW, m[b][v]);
}

// One channel at a time (the plain layout's last C % kW channels), folding in the same order.
template <WeightLayout L, typename Wt>
inline void FoldedTail(const FoldedParams& p, const FoldOrder& order, const Wt* weights, uint32_t c, uint32_t batch,
                       const float* input, size_t in_stride, float* output, size_t out_stride) {
  const int64_t steps = p.steps, left = p.window_left;
  const size_t cin = p.in_channels, channels = p.out_channels;
  const FoldedRows<L> rows(p);
  const Wt* wc = weights + rows.Col(c);
  for (uint32_t b = 0; b < batch; ++b) {
    const float* x = input + b * in_stride;
    float m = 0.0f;
    for (int64_t j = 0; j < steps; ++j) {
      const int64_t t = order.At(j);
      const size_t k = p.kernel_of_step[t];
      float acc = kQuantisedWeights<Wt> ? 0.0f : p.bias[k * channels + c];
      const Taps r = TapsOf(p, t);
      const size_t row_begin = FoldedRow(p, k, static_cast<size_t>(r.begin));
      for (int64_t d = r.begin; d < r.end; ++d) {
        const float* xr = x + static_cast<size_t>(t - left + d) * cin;
        const size_t row = row_begin + static_cast<size_t>(d - r.begin) * cin;
        for (size_t i = 0; i < cin; ++i) acc += ScalarW(wc + (row + i) * rows.stride) * xr[i];
      }
      if (kQuantisedWeights<Wt>) acc = acc * p.scales[k * channels + c] + p.bias[k * channels + c];
      if (j == 0 || acc > m) m = acc;
    }
    output[b * out_stride + c] = m;
  }
}

// Channel blocks of 4 vectors with a compile-time input width, vehicles in fours, then pairs;
// returns the first channel left for the generic loops.
template <WeightLayout L, int CIN, typename Wt>
uint32_t FoldedWide(const FoldedParams& p, const FoldOrder& order, const Wt* weights, uint32_t batch,
                    const float* input, size_t in_stride, float* output, size_t out_stride) {
  const uint32_t wide = p.out_channels / (4 * kW) * (4 * kW);  // a multiple of the quad block's width too
  const uint32_t quads = batch / 4 * 4;
  for (uint32_t c = 0; c < wide && quads > 0; c += kQuadVectors * kW) {
    for (uint32_t b = 0; b < quads; b += 4) {
      const float* const x[4] = {input + b * in_stride, input + (b + 1) * in_stride, input + (b + 2) * in_stride,
                                 input + (b + 3) * in_stride};
      float* const y[4] = {output + b * out_stride, output + (b + 1) * out_stride, output + (b + 2) * out_stride,
                           output + (b + 3) * out_stride};
      FoldedQuadBlock<L, kQuadVectors, CIN>(p, order, weights, c, x, y);
    }
  }
  uint32_t c = 0;
  for (; c + 4 * kW <= p.out_channels; c += 4 * kW) {
    uint32_t b = quads;
    for (; b + 2 <= batch; b += 2) {
      FoldedPairBlock<L, 4, CIN>(p, order, weights, c, input + b * in_stride, input + (b + 1) * in_stride,
                                 output + b * out_stride, output + (b + 1) * out_stride);
    }
    if (b < batch) {
      FoldedBlock<L, 4, CIN>(p, order, weights, c, 1, input + b * in_stride, in_stride, output + b * out_stride,
                             out_stride);
    }
  }
  return c;
}

template <WeightLayout L, typename Wt>
void Folded(const FoldedParams& p, const Wt* weights, uint32_t batch, const float* input, size_t in_stride,
            float* output, size_t out_stride) {
  const FoldOrder order(p);
  uint32_t c = 0;
  if (p.in_channels == 2) c = FoldedWide<L, 2>(p, order, weights, batch, input, in_stride, output, out_stride);
  if (p.in_channels == 4) c = FoldedWide<L, 4>(p, order, weights, batch, input, in_stride, output, out_stride);
  for (; c + 4 * kW <= p.out_channels; c += 4 * kW) {
    FoldedBlock<L, 4, 0>(p, order, weights, c, batch, input, in_stride, output, out_stride);
  }
  for (; c + kW <= p.out_channels; c += kW) {
    FoldedBlock<L, 1, 0>(p, order, weights, c, batch, input, in_stride, output, out_stride);
  }
  for (; c < p.out_channels; ++c) FoldedTail<L>(p, order, weights, c, batch, input, in_stride, output, out_stride);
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

void FoldedI8(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
              size_t out_stride) {
  Folded<WeightLayout::kPlain>(p, p.kernels_i8, batch, input, in_stride, output, out_stride);
}

void FoldedI8Blocked(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
                     size_t out_stride) {
  Folded<WeightLayout::kBlocked16>(p, p.kernels_i8, batch, input, in_stride, output, out_stride);
}
