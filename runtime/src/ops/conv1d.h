// Conv1D: 'same' zero padding, stride 1, input [T][Cin] -> output [T][Cout]; only before the pool.
#ifndef TRAJCAST_RUNTIME_OPS_CONV1D_H_
#define TRAJCAST_RUNTIME_OPS_CONV1D_H_

#include "ops/op.h"

namespace trajcast::internal {

// The op's unit (a function, not an extern object: on a bare-metal PIC build an extern object
// is reached through a GOT that a minimal linker script may not load).
const OpDef& Conv1DOp();

constexpr OpNeeds PrepareConv1D(uint32_t steps, uint32_t in, uint32_t out, uint32_t kernel) {
  return OpNeeds{size_t{steps} * out, ValidTaps(steps, kernel, (kernel - 1) / 2) * in * out, WeightType::kFloat32};
}

}  // namespace trajcast::internal

#endif  // TRAJCAST_RUNTIME_OPS_CONV1D_H_
