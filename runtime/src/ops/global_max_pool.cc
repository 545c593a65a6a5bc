#include "ops/global_max_pool.h"

#include "ops/checks.h"

namespace trajcast::internal {
namespace {

Status Check(const s::Layer& /*layer*/, LayerShape* shape, OpNeeds* needs) {
  if (shape->pooled) return Status::kModelBadShape;
  shape->pooled = true;
  *needs = PrepareGlobalMaxPool(shape->steps, shape->width);
  return Status::kOk;
}

void Build(const s::Layer& /*layer*/, LayerShape* shape, Step* step) {
  step->op = OpKind::kGlobalMaxPool1D;
  step->weights = WeightType::kFloat32;
  step->layout = WeightLayout::kPlain;
  step->multiply_adds = PrepareGlobalMaxPool(shape->steps, shape->width).multiply_adds;
  step->params.global_max_pool = GlobalMaxPoolParams{shape->steps, shape->width};
  shape->pooled = true;
}

bool FitsVectors(const Step& /*step*/, uint32_t /*vector_floats*/) { return true; }  // any C: scalar tail

void Run(const Step& step, uint32_t batch, const float* in, float* out, size_t stride) {
  for (uint32_t v = 0; v < batch; ++v) {
    step.kernel.global_max_pool(step.params.global_max_pool, in + v * stride, out + v * stride);
  }
}

}  // namespace

const OpDef& GlobalMaxPoolOp() {
  static constexpr OpDef kOp{OpKind::kGlobalMaxPool1D, &Check, &Build, &FitsVectors, &Run};
  return kOp;
}

}  // namespace trajcast::internal
