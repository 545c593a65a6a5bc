// Scalar reference kernels: the plainest correct loops, float accumulation in input order.
#ifndef TRAJCAST_RUNTIME_KERNELS_REFERENCE_REFERENCE_H_
#define TRAJCAST_RUNTIME_KERNELS_REFERENCE_REFERENCE_H_

#include "kernels/kernels.h"

namespace trajcast::internal::reference {

uint64_t Conv1D(const Conv1DParams& p, const float* input, float* output);
uint64_t Dense(const DenseParams& p, const float* input, float* output);
uint64_t GlobalMaxPool(uint32_t steps, uint32_t channels, const float* input, float* output);

inline float Activate(Activation a, float v) { return (a == Activation::kRelu && v < 0.0f) ? 0.0f : v; }

const KernelSet& Kernels();

}  // namespace trajcast::internal::reference

#endif  // TRAJCAST_RUNTIME_KERNELS_REFERENCE_REFERENCE_H_
