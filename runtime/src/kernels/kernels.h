// Kernel interface: one function pointer per op, bound per layer at Init (planner.cc) from the
// kernel set of the chosen path. Sets: kernels/reference/ (scalar, always built), kernels/simd/
// (AVX2+FMA, AVX-512, NEON, one source instantiated per instruction set). Every set must match
// the float64 reference within the tolerance the tests state.
//
// Kernels compute; they do not count. The work counter comes from the plan (each op's prepare
// step, ops.h). Loop bounds depend on shapes only, never on values. Inputs and outputs never
// overlap. Batched kernels take `batch` vehicles, vehicle b's data at in + b * in_stride floats.
// Weights are read in place from the model bytes, in the layout the schema stores (the folded op:
// plain or blocked by 16 output channels, one kernel per layout, bound at Init).
#ifndef TRAJCAST_RUNTIME_KERNELS_KERNELS_H_
#define TRAJCAST_RUNTIME_KERNELS_KERNELS_H_

#include <cstddef>
#include <cstdint>

namespace trajcast::internal {

enum class Activation : uint8_t { kLinear = 0, kRelu = 1 };

// The order of a weight tensor (schema WeightLayout): kPlain as stated at each op; kBlocked16
// output channels in blocks of 16, each block contiguous (C % 16 == 0): Conv1D
// [Cout / 16][K][Cin][16], folded [C / 16][num_kernels][R][Cin][16].
enum class WeightLayout : uint8_t { kPlain = 0, kBlocked16 = 1 };
inline constexpr uint32_t kLayoutBlock = 16;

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
  const uint16_t* weights_f16;   // [out][in] binary16 (Float16 Dense, schema 1.5), else null
};


// The folded Conv1D* -> GlobalMaxPool1D chain (schema FoldedConvPool):
//   y[t][c] = bias[k][c] + sum_{d, i} W[k][d][i][c] * x[t - window_left + d][i], k = kernel_of_step[t]
//   out[c] = max_t y[t][c]; taps outside [0, steps) are skipped.
// Int8 files (schema 1.4): W = q * scale[k][c], and the scale multiplies the integer-weight sum
// once per position: y[t][c] = bias[k][c] + scale[k][c] * sum_{d, i} q[k][d][i][c] * x[...].
struct FoldedParams {
  uint32_t steps;          // T
  uint32_t in_channels;    // Cin
  uint32_t out_channels;   // C
  uint32_t window;         // R
  uint32_t window_left;    // < R
  const uint32_t* kernel_of_step;  // [T]
  const float* kernels;            // [num_kernels][R][Cin][C] (Float32 files), else null
  const uint16_t* kernels_f16;     // the same in binary16 (Float16 files), else null
  const int8_t* kernels_i8;        // the same quantised, q in [-127, 127] (Int8 files), else null
  const float* scales;             // [num_kernels][C] (Int8 files), else null
  const float* bias;               // [num_kernels][C]
  uint32_t num_kernels;            // bias has num_kernels x C floats
  WeightLayout layout;             // the order of kernels / kernels_f16
};

// input [T][Cin] -> output [T][Cout].
using Conv1DFn = void (*)(const Conv1DParams& p, const float* input, float* output);
// input [batch][in] (stride in_stride) -> output [batch][out] (stride out_stride).
using DenseFn = void (*)(const DenseParams& p, uint32_t batch, const float* input, size_t in_stride,
                         float* output, size_t out_stride);
// input [T][C] -> output [C], the maximum over time (first maximum on ties). T >= 1.
using GlobalMaxPoolFn = void (*)(uint32_t steps, uint32_t channels, const float* input, float* output);
// input [batch][T][Cin] (stride in_stride) -> output [batch][C] (stride out_stride).
using FoldedFn = void (*)(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride,
                          float* output, size_t out_stride);

struct KernelSet {
  const char* name;
  Conv1DFn conv1d;          // WeightLayout::kPlain
  Conv1DFn conv1d_blocked;  // WeightLayout::kBlocked16
  DenseFn dense;
  DenseFn dense_f16;  // DenseParams::weights_f16 (schema 1.5)
  GlobalMaxPoolFn global_max_pool;
  FoldedFn folded_f32;          // WeightLayout::kPlain
  FoldedFn folded_f16;
  FoldedFn folded_f32_blocked;  // WeightLayout::kBlocked16
  FoldedFn folded_f16_blocked;
  FoldedFn folded_i8;           // WeightLayout::kPlain
  FoldedFn folded_i8_blocked;   // WeightLayout::kBlocked16
  uint32_t vector_floats;  // floats per SIMD register (1 for scalar): layers narrower go scalar
};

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
