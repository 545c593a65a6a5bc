#include "ops/folded_conv_pool.h"

#include "ops/checks.h"

namespace trajcast::internal {
namespace {

// Int8 weights: q = -128 has no symmetric partner and is refused; scales are finite and >= 0.
Status CheckInt8(const s::FoldedConvPool* f, uint64_t count) {
  if (f->kernels_i8() == nullptr || f->kernels_i8()->size() != count) return Status::kModelBadShape;
  if (f->kernel_scales()->size() != f->bias()->size()) return Status::kModelBadShape;
  for (int8_t q : *f->kernels_i8()) {
    if (q == -128) return Status::kModelBadShape;
  }
  if (!AllFinite(f->kernel_scales())) return Status::kModelNonFinite;
  for (float scale : *f->kernel_scales()) {
    if (scale < 0.0f) return Status::kModelBadShape;
  }
  return Status::kOk;
}

// Exactly the weight vector weight_type names (scales only with Int8), with the right count.
Status CheckKernels(const s::FoldedConvPool* f, uint64_t count) {
  const int vectors = (f->kernels() != nullptr) + (f->kernels_f16() != nullptr) + (f->kernels_i8() != nullptr);
  const bool int8 = f->weight_type() == s::WeightType::Int8;
  if (vectors != 1 || (f->kernel_scales() != nullptr) != int8) return Status::kModelBadShape;
  switch (f->weight_type()) {
    case s::WeightType::Float32:
      if (f->kernels() == nullptr || f->kernels()->size() != count) return Status::kModelBadShape;
      return AllFinite(f->kernels()) ? Status::kOk : Status::kModelNonFinite;
    case s::WeightType::Float16:
      if (f->kernels_f16() == nullptr || f->kernels_f16()->size() != count) return Status::kModelBadShape;
      return AllFiniteHalf(f->kernels_f16()) ? Status::kOk : Status::kModelNonFinite;
    case s::WeightType::Int8:
      return CheckInt8(f, count);
    default:
      return Status::kModelUnsupported;
  }
}

// Schema 1.7: the trimmed kernels' tap ranges hold every tap each position reads inside the
// sequence, and the rows add up. Sets *rows to the rows stored (num_kernels x R x Cin untrimmed).
Status CheckTrimmedTaps(const s::FoldedConvPool* f, uint32_t num_kernels, uint64_t* rows) {
  const auto* first_tap = f->kernel_first_tap();
  const auto* first_row = f->kernel_first_row();
  const uint64_t cin = f->in_channels(), window = f->window();
  *rows = uint64_t{num_kernels} * window * cin;
  if (first_tap == nullptr && first_row == nullptr) return Status::kOk;
  if (first_tap == nullptr || first_row == nullptr) return Status::kModelBadShape;
  if (first_tap->size() != num_kernels || first_row->size() != uint64_t{num_kernels} + 1 || first_row->Get(0) != 0) {
    return Status::kModelBadShape;
  }
  for (uint32_t k = 0; k < num_kernels; ++k) {
    const uint64_t begin = first_row->Get(k), end = first_row->Get(k + 1);
    if (end < begin || (end - begin) % cin != 0 || first_tap->Get(k) + (end - begin) / cin > window) {
      return Status::kModelBadShape;
    }
  }
  const int64_t steps = f->steps(), left = f->window_left();
  for (int64_t t = 0; t < steps; ++t) {  // each position's taps inside [0, steps) are stored
    const uint32_t k = f->kernel_of_step()->Get(static_cast<uint32_t>(t));
    const int64_t d_begin = left - t > 0 ? left - t : 0;
    const int64_t d_end = steps - t + left < int64_t(window) ? steps - t + left : int64_t(window);
    const int64_t stored_begin = first_tap->Get(k);
    const int64_t stored_end = stored_begin + int64_t(first_row->Get(k + 1) - first_row->Get(k)) / int64_t(cin);
    if (d_end > d_begin && (d_begin < stored_begin || d_end > stored_end)) return Status::kModelBadShape;
  }
  *rows = first_row->Get(num_kernels);
  return Status::kOk;
}

// Shapes, index ranges, weight counts and finiteness; only as the first op of a network.
Status Check(const s::Layer& layer, LayerShape* shape, OpNeeds* needs) {
  const s::FoldedConvPool* f = layer.op_as_FoldedConvPool();
  if (shape->pooled || shape->width != shape->input_channels) return Status::kModelBadShape;
  if (f->steps() != shape->steps || f->in_channels() != shape->input_channels) return Status::kModelBadShape;
  if (f->out_channels() == 0 || f->window() == 0 || f->window_left() >= f->window()) return Status::kModelBadShape;
  if (f->out_channels() > kMaxChannels || f->window() > kMaxWindow) return Status::kModelTooLarge;
  const auto* ks = f->kernel_of_step();
  const auto* bias = f->bias();
  if (ks == nullptr || bias == nullptr || ks->size() != shape->steps) return Status::kModelBadShape;
  if (bias->size() == 0 || bias->size() % f->out_channels() != 0) return Status::kModelBadShape;
  const uint32_t num_kernels = bias->size() / f->out_channels();
  if (num_kernels > shape->steps) return Status::kModelBadShape;  // at most one kernel per position
  for (uint32_t k : *ks) {
    if (k >= num_kernels) return Status::kModelBadShape;
  }
  if (f->weight_layout() == s::WeightLayout::TapPairs4) {  // schema 1.6: Int8, whole 4-channel blocks, tap pairs
    if (f->weight_type() != s::WeightType::Int8) return Status::kModelUnsupported;
    if (f->out_channels() % kTapPairsBlock != 0 || f->in_channels() % 2 != 0) return Status::kModelBadShape;
  } else {
    TRAJCAST_RETURN_IF_ERROR(CheckLayout(f->weight_layout(), f->out_channels()));
  }
  if (!AllFinite(bias)) return Status::kModelNonFinite;
  uint64_t rows = 0;
  TRAJCAST_RETURN_IF_ERROR(CheckTrimmedTaps(f, num_kernels, &rows));
  TRAJCAST_RETURN_IF_ERROR(CheckKernels(f, rows * f->out_channels()));
  *needs = PrepareFolded(shape->steps, f->in_channels(), f->out_channels(), f->window(), f->window_left(),
                         static_cast<WeightType>(f->weight_type()));
  shape->pooled = true;
  shape->width = f->out_channels();
  return Status::kOk;
}

void Build(const s::Layer& layer, LayerShape* shape, Step* step) {
  const s::FoldedConvPool* f = layer.op_as_FoldedConvPool();
  step->op = OpKind::kFoldedConvPool;
  step->weights = static_cast<WeightType>(f->weight_type());
  step->layout = static_cast<WeightLayout>(f->weight_layout());
  step->multiply_adds =
      PrepareFolded(shape->steps, f->in_channels(), f->out_channels(), f->window(), f->window_left()).multiply_adds;
  step->weight_bytes = BytesOf(f->kernels()) + BytesOf(f->kernels_f16()) + BytesOf(f->kernels_i8()) +
                       BytesOf(f->kernel_scales()) + BytesOf(f->bias()) + BytesOf(f->kernel_first_tap()) +
                       BytesOf(f->kernel_first_row());
  FoldedParams& p = step->params.folded;
  p.steps = shape->steps;
  p.in_channels = f->in_channels();
  p.out_channels = f->out_channels();
  p.window = f->window();
  p.window_left = f->window_left();
  p.kernel_of_step = f->kernel_of_step()->data();
  p.kernels = DataOrNull(f->kernels());
  p.kernels_f16 = DataOrNull(f->kernels_f16());
  p.kernels_i8 = f->kernels_i8() != nullptr ? f->kernels_i8()->data() : nullptr;
  p.scales = DataOrNull(f->kernel_scales());
  p.bias = f->bias()->data();
  p.num_kernels = f->bias()->size() / f->out_channels();
  p.layout = step->layout;
  p.first_tap = DataOrNull(f->kernel_first_tap());
  p.first_row = DataOrNull(f->kernel_first_row());
  shape->pooled = true;
  shape->width = f->out_channels();
}

bool FitsVectors(const Step& /*step*/, uint32_t /*vector_floats*/) { return true; }  // vector and tail code

void Run(const Step& step, uint32_t batch, const float* in, float* out, size_t stride) {
  step.kernel.folded(step.params.folded, batch, in, stride, out, stride);
}

}  // namespace

const OpDef& FoldedConvPoolOp() {
  static constexpr OpDef kOp{OpKind::kFoldedConvPool, &Check, &Build, &FitsVectors, &Run};
  return kOp;
}

}  // namespace trajcast::internal
