// Kernel interface: each op's params and function type, and the table of variants a kernel set
// carries, keyed by (op, weight type, layout); Init binds each plan step to one (planner.cc). Sets: kernels/reference/ (scalar, always built), kernels/simd/
// (AVX2+FMA, AVX-512, NEON, one source instantiated per instruction set). Every set must match
// the float64 reference within the tolerance the tests state.
//
// Kernels compute; they do not count. The work counter comes from the plan (each op's prepare
// step, ops/). Loop bounds depend on shapes only, never on values. Inputs and outputs never
// overlap. Batched kernels take `batch` vehicles, vehicle b's data at in + b * in_stride floats.
// Weights are read in place from the model bytes, in the layout the schema stores (the folded op:
// plain or blocked by 16 output channels, one kernel per layout, bound at Init).
#ifndef TRAJCAST_RUNTIME_KERNELS_KERNELS_H_
#define TRAJCAST_RUNTIME_KERNELS_KERNELS_H_

#include <cstddef>
#include <cstdint>

#include "trajcast/forecaster.h"  // WeightType

namespace trajcast::internal {

enum class Activation : uint8_t { kLinear = 0, kRelu = 1 };

// The order of a weight tensor (schema WeightLayout): kPlain as stated at each op; kBlocked16
// output channels in blocks of 16, each block contiguous (C % 16 == 0): Conv1D
// [Cout / 16][K][Cin][16], folded [C / 16][num_kernels][R][Cin][16]. kTapPairs4 (folded Int8
// only, C % 4 == 0, Cin even): what the Cortex-M7 SMLAD kernel reads, [C / 4][num_kernels]
// [R * Cin / 2][2][2][2]: per block of 4 channels and kernel, the rows r = d * Cin + i in pairs,
// for each channel pair (c, c + 1) the bytes [row 2p: c, c + 1][row 2p + 1: c, c + 1], so one
// 32-bit word unpacks (SXTB16) into the two rows' weights of c and, rotated by 8, of c + 1.
enum class WeightLayout : uint8_t { kPlain = 0, kBlocked16 = 1, kTapPairs4 = 2 };
inline constexpr uint32_t kLayoutBlock = 16;
inline constexpr uint32_t kTapPairsBlock = 4;  // channels per block of kTapPairs4

// Index of channel c of stored row `row` (FoldedRow + i) in a kTapPairs4 tensor of `rows` rows.
constexpr size_t TapPairs4Index(size_t rows, size_t row, size_t c) {
  return ((c / kTapPairsBlock) * (rows / 2) + row / 2) * 8 + ((c % 4) / 2) * 4 + (row % 2) * 2 + c % 2;
}

struct Conv1DParams {
  uint32_t steps;         // T
  uint32_t in_channels;   // Cin
  uint32_t out_channels;  // Cout
  uint32_t kernel_size;   // K; zero 'same' padding, pad_left = (K - 1) / 2, stride 1
  Activation activation;
  const float* weights;   // [Cout][K][Cin] (kPlain) or [Cout / 16][K][Cin][16] (kBlocked16)
  const float* bias;      // [Cout]
  WeightLayout layout;
};

struct DenseParams {
  uint32_t in_features;
  uint32_t out_features;
  Activation activation;
  const float* weights;          // [out][in] (Float32 Dense), else null
  const float* bias;             // [out]
  const uint16_t* weights_f16;   // [out][in] binary16 (Float16 Dense), else null
  // Int8 Dense (schema 1.6): weight[o][i] = weights_i8[o][i] * scales[o]; both null otherwise.
  const int8_t* weights_i8;      // [out][in], q in [-127, 127]
  const float* scales;           // [out]
};


// The folded Conv1D* -> GlobalMaxPool1D chain (schema FoldedConvPool):
//   y[t][c] = bias[k][c] + sum_{d, i} W[k][d][i][c] * x[t - window_left + d][i], k = kernel_of_step[t]
//   out[c] = max_t y[t][c]; taps outside [0, steps) are skipped.
// Int8 weights: W = q * scale[k][c], and the scale multiplies the integer-weight sum
// once per position: y[t][c] = bias[k][c] + scale[k][c] * sum_{d, i} q[k][d][i][c] * x[...].
struct FoldedParams {
  uint32_t steps;          // T
  uint32_t in_channels;    // Cin
  uint32_t out_channels;   // C
  uint32_t window;         // R
  uint32_t window_left;    // < R
  const uint32_t* kernel_of_step;  // [T]
  const float* kernels;            // [num_kernels][R][Cin][C] (Float32 weights), else null
  const uint16_t* kernels_f16;     // the same in binary16 (Float16 weights), else null
  const int8_t* kernels_i8;        // the same quantised, q in [-127, 127] (Int8 weights), else null
  const float* scales;             // [num_kernels][C] (Int8 weights), else null
  const float* bias;               // [num_kernels][C]
  uint32_t num_kernels;            // bias has num_kernels x C floats
  WeightLayout layout;             // the order of kernels / kernels_f16 / kernels_i8
  // Trimmed kernels (schema 1.7), else both null: kernel k stores the taps from first_tap[k] on,
  // from row first_row[k] (a row = one tap and input channel). The layouts above read
  // "[num_kernels][R][Cin]" as the FoldedStoredRows rows (Plain [rows][C], Blocked16
  // [C / 16][rows][16], TapPairs4 [C / 4][rows / 2][2][2][2]).
  const uint32_t* first_tap;       // [num_kernels]
  const uint32_t* first_row;       // [num_kernels + 1]
};

// The rows stored: first_row[num_kernels], or num_kernels x R x Cin untrimmed. (Computed, not a
// field: every plan step holds a FoldedParams-sized union, so each field costs every step.)
inline size_t FoldedStoredRows(const FoldedParams& p) {
  return p.first_row != nullptr ? p.first_row[p.num_kernels] : size_t{p.num_kernels} * p.window * p.in_channels;
}

// The row of tap d, input channel 0, of kernel k; d is a tap some position of k reads inside the
// sequence (the file is verified to store those).
inline size_t FoldedRow(const FoldedParams& p, size_t k, size_t d) {
  if (p.first_row == nullptr) return (k * p.window + d) * p.in_channels;
  return p.first_row[k] + (d - p.first_tap[k]) * p.in_channels;
}

struct GlobalMaxPoolParams {
  uint32_t steps;     // T >= 1
  uint32_t channels;  // C
};

// Flatten (schema 1.6): [T][C] -> [T * C] in place; no kernel (ops/flatten.h).
struct FlattenParams {
  uint32_t steps;     // T
  uint32_t channels;  // C
};

// input [batch][T][Cin] (stride in_stride) -> output [batch][T][Cout] (stride out_stride). Each
// vehicle's result is the same whatever the batch: the batch only lets a channel group's weights
// serve every vehicle while they are in cache.
using Conv1DFn = void (*)(const Conv1DParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
                          size_t out_stride);
// input [batch][in] (stride in_stride) -> output [batch][out] (stride out_stride).
using DenseFn = void (*)(const DenseParams& p, uint32_t batch, const float* input, size_t in_stride,
                         float* output, size_t out_stride);
// input [T][C] -> output [C], the maximum over time (first maximum on ties).
using GlobalMaxPoolFn = void (*)(const GlobalMaxPoolParams& p, const float* input, float* output);
// input [batch][T][Cin] (stride in_stride) -> output [batch][C] (stride out_stride).
using FoldedFn = void (*)(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride,
                          float* output, size_t out_stride);

// The ops the runtime runs (each one unit in ops/: its params above, checks, prepare step, kernel).
// kFlatten has no kernel (a view of its input, ops/flatten.h): no set lists it.
enum class OpKind : uint8_t { kConv1D, kDense, kGlobalMaxPool1D, kFoldedConvPool, kFlatten };

// A kernel function of any op; the member in use is the one of the entry's (or step's) op.
union KernelFn {
  Conv1DFn conv1d;
  DenseFn dense;
  GlobalMaxPoolFn global_max_pool;
  FoldedFn folded;
  constexpr KernelFn() : conv1d(nullptr) {}
  constexpr KernelFn(Conv1DFn f) : conv1d(f) {}  // NOLINT: implicit on purpose (Kernel() below)
  constexpr KernelFn(DenseFn f) : dense(f) {}
  constexpr KernelFn(GlobalMaxPoolFn f) : global_max_pool(f) {}
  constexpr KernelFn(FoldedFn f) : folded(f) {}
};

// One kernel variant, keyed by what it runs: the op (from the function's type), the weight type it
// reads and their order. A set lists its variants in any order; Init looks a step's key up.
struct KernelEntry {
  OpKind op;
  WeightType weights;
  WeightLayout layout;
  KernelFn fn;
};
constexpr KernelEntry Kernel(WeightType w, WeightLayout l, Conv1DFn f) { return {OpKind::kConv1D, w, l, f}; }
constexpr KernelEntry Kernel(WeightType w, WeightLayout l, DenseFn f) { return {OpKind::kDense, w, l, f}; }
constexpr KernelEntry Kernel(GlobalMaxPoolFn f) {  // no weights
  return {OpKind::kGlobalMaxPool1D, WeightType::kFloat32, WeightLayout::kPlain, f};
}
constexpr KernelEntry Kernel(WeightType w, WeightLayout l, FoldedFn f) { return {OpKind::kFoldedConvPool, w, l, f}; }

// The kernels of one path. The scalar set (kernels/reference/) has every variant Init accepts;
// another set may leave some out, and a step whose variant it lacks runs the scalar one.
struct KernelSet {
  const char* name;
  uint32_t vector_floats;  // floats per SIMD register (1 for scalar): ops narrower go scalar
  const KernelEntry* entries;
  uint32_t num_entries;
};

// The set's variant for this key, or null.
inline const KernelEntry* FindKernel(const KernelSet& set, OpKind op, WeightType w, WeightLayout l) {
  for (uint32_t i = 0; i < set.num_entries; ++i) {
    const KernelEntry& e = set.entries[i];
    if (e.op == op && e.weights == w && e.layout == l) return &e;
  }
  return nullptr;
}

// IEEE 754 binary16 bits -> float (exact; every half is a float).
inline float HalfToFloat(uint16_t h) {
#if defined(__ARM_FP16_FORMAT_IEEE) && defined(__ARM_FP) && (__ARM_FP & 2)
  // An FPU with half-precision conversion does it in one instruction (Cortex-M7 FPv5 VCVTB,
  // AArch64 FCVT) instead of the bit manipulation below: the same float for every finite half
  // (Init refuses non-finite ones). The portable scalar kernels read fp16 weights through this.
  __fp16 f;
  __builtin_memcpy(&f, &h, sizeof f);
  return static_cast<float>(f);
#else
  const uint32_t sign = static_cast<uint32_t>(h & 0x8000u) << 16;
  const uint32_t exp = (h >> 10) & 0x1fu;
  uint32_t man = h & 0x3ffu;
  uint32_t bits;
  if (exp == 0) {
    if (man == 0) {
      bits = sign;
    } else {  // subnormal: normalise
      uint32_t shift = 0;
      while ((man & 0x400u) == 0) {
        man <<= 1;
        ++shift;
      }
      bits = sign | ((113u - shift) << 23) | ((man & 0x3ffu) << 13);
    }
  } else if (exp == 31) {
    bits = sign | 0x7f800000u | (man << 13);
  } else {
    bits = sign | ((exp + 112u) << 23) | (man << 13);
  }
  float f;
  __builtin_memcpy(&f, &bits, sizeof f);
  return f;
#endif
}

}  // namespace trajcast::internal

#endif  // TRAJCAST_RUNTIME_KERNELS_KERNELS_H_
