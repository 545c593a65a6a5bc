// The ops the runtime knows, by the model file's layer type and by kind.
#include "ops/checks.h"
#include "ops/conv1d.h"
#include "ops/dense.h"
#include "ops/flatten.h"
#include "ops/folded_conv_pool.h"
#include "ops/global_max_pool.h"

namespace trajcast::internal {

const OpDef* OpOfLayer(const schema::Layer& layer) {
  switch (layer.op_type()) {
    case s::LayerOp::Conv1D: return &Conv1DOp();
    case s::LayerOp::GlobalMaxPool1D: return &GlobalMaxPoolOp();
    case s::LayerOp::Dense: return &DenseOp();
    case s::LayerOp::FoldedConvPool: return &FoldedConvPoolOp();
    case s::LayerOp::Flatten: return &FlattenOp();
    default: return nullptr;  // NONE, or a member from a newer schema
  }
}

const OpDef& OpOf(OpKind kind) {
  switch (kind) {
    case OpKind::kConv1D: return Conv1DOp();
    case OpKind::kDense: return DenseOp();
    case OpKind::kGlobalMaxPool1D: return GlobalMaxPoolOp();
    case OpKind::kFlatten: return FlattenOp();
    case OpKind::kFoldedConvPool: break;
  }
  return FoldedConvPoolOp();
}

}  // namespace trajcast::internal
