// GlobalMaxPool1D: [T][C] -> [C], the maximum over time; ends the Conv1D stack.
#ifndef TRAJCAST_RUNTIME_OPS_GLOBAL_MAX_POOL_H_
#define TRAJCAST_RUNTIME_OPS_GLOBAL_MAX_POOL_H_

#include "ops/op.h"

namespace trajcast::internal {

// The op's unit (a function, not an extern object: on a bare-metal PIC build an extern object
// is reached through a GOT that a minimal linker script may not load).
const OpDef& GlobalMaxPoolOp();

constexpr OpNeeds PrepareGlobalMaxPool(uint32_t /*steps*/, uint32_t channels) {
  return OpNeeds{channels, 0, WeightType::kFloat32};
}

}  // namespace trajcast::internal

#endif  // TRAJCAST_RUNTIME_OPS_GLOBAL_MAX_POOL_H_
