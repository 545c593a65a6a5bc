// Checks several ops share: finiteness, weight counts, layouts, activations. Reads the generated
// schema, as only model_check.cc and the op units do.
#ifndef TRAJCAST_RUNTIME_OPS_CHECKS_H_
#define TRAJCAST_RUNTIME_OPS_CHECKS_H_

#include <cmath>
#include <cstdint>

#include "kernels/kernels.h"
#include "trajcast/forecaster.h"
#include "trajcast_model_generated.h"

namespace trajcast::internal {

namespace s = ::trajcast::schema;
using FloatVector = ::flatbuffers::Vector<float>;
using HalfVector = ::flatbuffers::Vector<uint16_t>;

// Bytes a vector of the model file holds (0 when absent): what a kernel reading it all moves.
template <typename T>
inline uint64_t BytesOf(const ::flatbuffers::Vector<T>* v) {
  return v != nullptr ? uint64_t{v->size()} * sizeof(T) : 0;
}

inline bool AllFinite(const FloatVector* v) {
  const float* p = v->data();
  for (uint32_t i = 0, n = v->size(); i < n; ++i) {
    if (!std::isfinite(p[i])) return false;
  }
  return true;
}

inline bool AllFiniteHalf(const HalfVector* v) {
  const uint16_t* p = v->data();
  for (uint32_t i = 0, n = v->size(); i < n; ++i) {
    if ((p[i] & 0x7c00u) == 0x7c00u) return false;  // exponent all ones: infinity or NaN
  }
  return true;
}

inline Status CheckWeights(const FloatVector* weights, const FloatVector* bias, uint64_t weight_count,
                           uint32_t bias_count) {
  if (weights == nullptr || bias == nullptr) return Status::kModelBadShape;
  if (weights->size() != weight_count || bias->size() != bias_count) return Status::kModelBadShape;
  if (!AllFinite(weights) || !AllFinite(bias)) return Status::kModelNonFinite;
  return Status::kOk;
}

// A layout this runtime reads; Blocked16 needs whole 16-channel blocks.
inline Status CheckLayout(s::WeightLayout layout, uint32_t out_channels) {
  switch (layout) {
    case s::WeightLayout::Plain: return Status::kOk;
    case s::WeightLayout::Blocked16: return out_channels % kLayoutBlock == 0 ? Status::kOk : Status::kModelBadShape;
    default: return Status::kModelUnsupported;
  }
}

inline Status CheckActivation(s::Activation a) {
  return (a == s::Activation::Linear || a == s::Activation::Relu) ? Status::kOk : Status::kModelUnsupported;
}

inline const float* DataOrNull(const FloatVector* v) { return v != nullptr ? v->data() : nullptr; }
inline const uint16_t* DataOrNull(const HalfVector* v) { return v != nullptr ? v->data() : nullptr; }
inline const uint32_t* DataOrNull(const ::flatbuffers::Vector<uint32_t>* v) { return v != nullptr ? v->data() : nullptr; }

}  // namespace trajcast::internal

#endif  // TRAJCAST_RUNTIME_OPS_CHECKS_H_
