// Dense: features [in] -> [out], after the time axis is pooled away; fp32 or binary16 weights.
#ifndef TRAJCAST_RUNTIME_OPS_DENSE_H_
#define TRAJCAST_RUNTIME_OPS_DENSE_H_

#include "ops/op.h"

namespace trajcast::internal {

// The op's unit (a function, not an extern object: on a bare-metal PIC build an extern object
// is reached through a GOT that a minimal linker script may not load).
const OpDef& DenseOp();

constexpr OpNeeds PrepareDense(uint32_t in, uint32_t out, WeightType weights = WeightType::kFloat32) {
  return OpNeeds{out, uint64_t{in} * out, weights};
}

}  // namespace trajcast::internal

#endif  // TRAJCAST_RUNTIME_OPS_DENSE_H_
