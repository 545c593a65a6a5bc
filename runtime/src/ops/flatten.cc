#include "ops/flatten.h"

#include "ops/checks.h"

namespace trajcast::internal {
namespace {

// Only on the time axis (not after a pool, a FoldedConvPool or another Flatten); the next layer
// must be a Dense of in_features == steps * channels (Dense's check compares with shape->width),
// and the network must not end here (LayerShape::needs_dense, checked by CheckNetwork).
Status Check(const s::Layer& /*layer*/, LayerShape* shape, OpNeeds* needs) {
  if (shape->pooled) return Status::kModelBadShape;
  *needs = PrepareFlatten(shape->steps, shape->width);
  shape->width = shape->steps * shape->width;  // both bounded (kMaxAlpha, kMaxChannels): no overflow
  shape->pooled = true;
  shape->needs_dense = true;
  return Status::kOk;
}

void Build(const s::Layer& /*layer*/, LayerShape* shape, Step* step) {
  step->op = OpKind::kFlatten;
  step->weights = WeightType::kFloat32;
  step->layout = WeightLayout::kPlain;
  step->multiply_adds = 0;
  step->params.flatten = FlattenParams{shape->steps, shape->width};
  shape->width = shape->steps * shape->width;
  shape->pooled = true;
}

bool FitsVectors(const Step& /*step*/, uint32_t /*vector_floats*/) { return true; }

}  // namespace

const OpDef& FlattenOp() {
  // run == nullptr: a view, no kernel (BindKernels binds none, RunNetwork passes the buffer on).
  static constexpr OpDef kOp{OpKind::kFlatten, &Check, &Build, &FitsVectors, nullptr};
  return kOp;
}

}  // namespace trajcast::internal
