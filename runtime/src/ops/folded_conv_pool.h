// FoldedConvPool: a linear Conv1D stack and its GlobalMaxPool1D folded into one op (export's
// exact folding): one kernel per distinct window position class, fp32, fp16 or int8 weights with
// per-channel scales, plain or blocked by 16 output channels (kernels.h states the formula).
#ifndef TRAJCAST_RUNTIME_OPS_FOLDED_CONV_POOL_H_
#define TRAJCAST_RUNTIME_OPS_FOLDED_CONV_POOL_H_

#include "ops/op.h"

namespace trajcast::internal {

inline constexpr uint32_t kMaxWindow = 4096;  // taps per position

// The op's unit (a function, not an extern object: on a bare-metal PIC build an extern object
// is reached through a GOT that a minimal linker script may not load).
const OpDef& FoldedConvPoolOp();

constexpr OpNeeds PrepareFolded(uint32_t steps, uint32_t in, uint32_t out, uint32_t window, uint32_t left,
                                WeightType weights = WeightType::kFloat32) {
  return OpNeeds{out, ValidTaps(steps, window, left) * in * out, weights};
}

}  // namespace trajcast::internal

#endif  // TRAJCAST_RUNTIME_OPS_FOLDED_CONV_POOL_H_
