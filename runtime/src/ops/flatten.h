// Flatten (schema 1.6): [T][C] -> [T * C], the same floats in the same order. It ends the time axis
// like GlobalMaxPool1D does, but keeps every position: Conv1D* -> Flatten -> Dense+ (no Conv1D: an
// MLP on the normalised input window). A row-major [T][C] activation already is the [T * C] vector,
// so the op is a view: it has no kernel, writes nothing and costs no multiply-add or kernel call;
// the forecaster hands the same buffer to the Dense after it (OpDef::run is null).
#ifndef TRAJCAST_RUNTIME_OPS_FLATTEN_H_
#define TRAJCAST_RUNTIME_OPS_FLATTEN_H_

#include "ops/op.h"

namespace trajcast::internal {

// The op's unit (a function, not an extern object, as the other ops).
const OpDef& FlattenOp();

// Its output is its input, seen as [T * C]: no floats beyond the incoming activation's.
constexpr OpNeeds PrepareFlatten(uint32_t steps, uint32_t channels) {
  return OpNeeds{static_cast<size_t>(steps) * channels, 0, WeightType::kFloat32};
}

}  // namespace trajcast::internal

#endif  // TRAJCAST_RUNTIME_OPS_FLATTEN_H_
