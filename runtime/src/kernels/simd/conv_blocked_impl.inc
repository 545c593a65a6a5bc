// Conv1D over WeightLayout::kBlocked16 weights ([Cout / 16][K][Cin][16]) as an outer product,
// included by simd_impl.inc (V, kW, Zero, Load, Set1, Fma, Max, Add, Store, TRAJCAST_UNROLL).
// A tile is NV weight vectors (NV * kW output channels) x TB positions of accumulators: per
// (k, i) the NV vectors are loaded once and each position's input x[t + k - pad][i] is
// broadcast once, NV * TB independent FMAs for NV + TB loads, no horizontal sums. Every output's
// sum runs bias, then (k, i) in order, whatever the tile, so the tiling changes no value.

// Accumulators per set: AVX-512 and NEON have 32 registers (4 x 6 = 24 accumulators), AVX2 16
// (2 x 6 = 12). NV * kW is a whole number of 16-channel blocks or less than one (kW <= 16).
constexpr int kConvNV = kW == 8 ? 2 : 4;
constexpr int kConvTB = 6;

// Output channels [o0, o0 + NV * kW) at positions [t0, t0 + TB), taps [kb, ke) (all positions
// of a tile share the tap range: the interior's full range, or one edge position's).
template <int NV, int TB>
inline void ConvTile(const Conv1DParams& p, uint32_t o0, int64_t t0, int64_t kb, int64_t ke, const float* input,
                     float* output) {
  const size_t cin = p.in_channels, k_size = p.kernel_size, cout = p.out_channels;
  const int64_t pad = (static_cast<int64_t>(k_size) - 1) / 2;
  const float* wc[NV];
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) {
    const size_t o = o0 + static_cast<size_t>(v) * kW;
    wc[v] = p.weights + (o / kLayoutBlock) * k_size * cin * kLayoutBlock + o % kLayoutBlock;
  }
  V acc[NV][TB];
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) {
    const V b = Load(p.bias + o0 + v * kW);
    TRAJCAST_UNROLL
    for (int t = 0; t < TB; ++t) acc[v][t] = b;
  }
  for (int64_t k = kb; k < ke; ++k) {
    const float* x = input + static_cast<size_t>(t0 + k - pad) * cin;
    const size_t row = static_cast<size_t>(k) * cin;
    for (size_t i = 0; i < cin; ++i) {
      V w[NV];
      TRAJCAST_UNROLL
      for (int v = 0; v < NV; ++v) w[v] = Load(wc[v] + (row + i) * kLayoutBlock);
      TRAJCAST_UNROLL
      for (int t = 0; t < TB; ++t) {
        const V xs = Set1(x[static_cast<size_t>(t) * cin + i]);
        TRAJCAST_UNROLL
        for (int v = 0; v < NV; ++v) acc[v][t] = Fma(w[v], xs, acc[v][t]);
      }
    }
  }
  const bool relu = p.activation == Activation::kRelu;
  TRAJCAST_UNROLL
  for (int t = 0; t < TB; ++t) {
    TRAJCAST_UNROLL
    for (int v = 0; v < NV; ++v) {
      Store(output + static_cast<size_t>(t0 + t) * cout + o0 + v * kW, relu ? Max(acc[v][t], Zero()) : acc[v][t]);
    }
  }
}

// One edge position (its own tap range), channels [o0, o0 + NV * kW): NV chains alone would
// leave the FMA units waiting on their latency, so even and odd input channels accumulate apart
// (2 x NV chains) and are added at the end. An edge position always takes this path, so its
// result does not depend on anything but the model and the input.
template <int NV>
inline void ConvEdge(const Conv1DParams& p, uint32_t o0, int64_t t, int64_t kb, int64_t ke, const float* input,
                     float* output) {
  const size_t cin = p.in_channels, k_size = p.kernel_size;
  const int64_t pad = (static_cast<int64_t>(k_size) - 1) / 2;
  const float* wc[NV];
  V a0[NV], a1[NV];
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) {
    const size_t o = o0 + static_cast<size_t>(v) * kW;
    wc[v] = p.weights + (o / kLayoutBlock) * k_size * cin * kLayoutBlock + o % kLayoutBlock;
    a0[v] = Load(p.bias + o);
    a1[v] = Zero();
  }
  for (int64_t k = kb; k < ke; ++k) {
    const float* x = input + static_cast<size_t>(t + k - pad) * cin;
    const size_t row = static_cast<size_t>(k) * cin;
    size_t i = 0;
    for (; i + 2 <= cin; i += 2) {
      const V x0 = Set1(x[i]), x1 = Set1(x[i + 1]);
      TRAJCAST_UNROLL
      for (int v = 0; v < NV; ++v) {
        a0[v] = Fma(Load(wc[v] + (row + i) * kLayoutBlock), x0, a0[v]);
        a1[v] = Fma(Load(wc[v] + (row + i + 1) * kLayoutBlock), x1, a1[v]);
      }
    }
    if (i < cin) {
      const V x0 = Set1(x[i]);
      TRAJCAST_UNROLL
      for (int v = 0; v < NV; ++v) a0[v] = Fma(Load(wc[v] + (row + i) * kLayoutBlock), x0, a0[v]);
    }
  }
  const bool relu = p.activation == Activation::kRelu;
  TRAJCAST_UNROLL
  for (int v = 0; v < NV; ++v) {
    const V sum = Add(a0[v], a1[v]);
    Store(output + static_cast<size_t>(t) * p.out_channels + o0 + v * kW, relu ? Max(sum, Zero()) : sum);
  }
}

// Every position for channels [o0, o0 + NV * kW): edge positions one at a time with their own
// tap range, the interior in tiles of kConvTB (the last tile overlapping the one before when the
// interior is not a whole number of tiles: recomputed positions get the same values).
template <int NV>
inline void ConvBlockedRows(const Conv1DParams& p, uint32_t o0, const float* input, float* output) {
  const int64_t steps = p.steps, k_size = p.kernel_size, pad = (k_size - 1) / 2;
  int64_t lo = pad < steps ? pad : steps;
  int64_t hi = steps - (k_size - 1 - pad);
  if (hi < lo) hi = lo;
  auto single = [&](int64_t t) {
    const int64_t kb = pad - t > 0 ? pad - t : 0;
    const int64_t ke = steps - t + pad < k_size ? steps - t + pad : k_size;
    ConvEdge<NV>(p, o0, t, kb, ke, input, output);
  };
  for (int64_t t = 0; t < lo; ++t) single(t);
  int64_t t = lo;
  for (; t + kConvTB <= hi; t += kConvTB) ConvTile<NV, kConvTB>(p, o0, t, 0, k_size, input, output);
  if (t < hi && hi - lo >= kConvTB) {
    ConvTile<NV, kConvTB>(p, o0, hi - kConvTB, 0, k_size, input, output);
    t = hi;
  }
  for (; t < steps; ++t) single(t);
}

void Conv1DBlocked(const Conv1DParams& p, const float* input, float* output) {
  // Channel groups outermost: a group's weights (K x Cin x NV * kW floats) are read once per tile
  // from L1/L2, in consecutive 16-float rows per block.
  uint32_t o = 0;
  for (; o + kConvNV * kW <= p.out_channels; o += kConvNV * kW) ConvBlockedRows<kConvNV>(p, o, input, output);
  for (; o + kW <= p.out_channels; o += kW) ConvBlockedRows<1>(p, o, input, output);
}
