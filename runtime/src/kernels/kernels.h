// Kernel interface: one function pointer per op, bound once at Init (model_check.cc). The scalar
// reference set lives in kernels/reference/; faster sets (SIMD, folded) go beside it and must
// match the reference within the tolerance the tests state.
//
// Every kernel returns the multiply-adds it executed, counted from its loop trips, so the work
// counter reflects what ran. Loop bounds depend on shapes only, never on values.
#ifndef TRAJCAST_RUNTIME_KERNELS_KERNELS_H_
#define TRAJCAST_RUNTIME_KERNELS_KERNELS_H_

#include <cstdint>

namespace trajcast::internal {

enum class Activation : uint8_t { kLinear = 0, kRelu = 1 };

struct Conv1DParams {
  uint32_t steps;         // T
  uint32_t in_channels;   // Cin
  uint32_t out_channels;  // Cout
  uint32_t kernel_size;   // K; zero 'same' padding, pad_left = (K - 1) / 2, stride 1
  Activation activation;
  const float* weights;   // [Cout][K][Cin]
  const float* bias;      // [Cout]
};

struct DenseParams {
  uint32_t in_features;
  uint32_t out_features;
  Activation activation;
  const float* weights;  // [out][in]
  const float* bias;     // [out]
};

// input [T][Cin] -> output [T][Cout]; input and output must not overlap.
using Conv1DFn = uint64_t (*)(const Conv1DParams& p, const float* input, float* output);
// input [in] -> output [out]; no overlap.
using DenseFn = uint64_t (*)(const DenseParams& p, const float* input, float* output);
// input [T][C] -> output [C], the maximum over time (first maximum on ties). T >= 1.
using GlobalMaxPoolFn = uint64_t (*)(uint32_t steps, uint32_t channels, const float* input, float* output);

struct KernelSet {
  const char* name;
  Conv1DFn conv1d;
  DenseFn dense;
  GlobalMaxPoolFn global_max_pool;
};

}  // namespace trajcast::internal

#endif  // TRAJCAST_RUNTIME_KERNELS_KERNELS_H_
