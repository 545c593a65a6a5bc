// GlobalMaxPool1D: [T][C] -> [C], the maximum over time; ends the Conv1D stack.
#ifndef TRAJCAST_RUNTIME_OPS_GLOBAL_MAX_POOL_H_
#define TRAJCAST_RUNTIME_OPS_GLOBAL_MAX_POOL_H_

#include "ops/op.h"

namespace trajcast::internal {

extern const OpDef kGlobalMaxPoolOp;

constexpr OpNeeds PrepareGlobalMaxPool(uint32_t /*steps*/, uint32_t channels) {
  return OpNeeds{channels, 0, WeightType::kFloat32};
}

}  // namespace trajcast::internal

#endif  // TRAJCAST_RUNTIME_OPS_GLOBAL_MAX_POOL_H_
