// The only translation unit that reads the generated schema: verification and plan building.
// Order of checks (the first failure wins): argument, size, alignment, identifier, FlatBuffers
// verifier, schema version, alpha/beta, strategy tiling, input features (1.3), each layer's
// shapes and values, normalisation, stored scratch size.
#include <cmath>

#include "ops.h"
#include "plan.h"
#include "trajcast_model_generated.h"

namespace trajcast::internal {
namespace {

namespace s = ::trajcast::schema;

// The schema is the one source of these values; the runtime's enums mirror it (casts below).
static_assert(static_cast<int>(Activation::kLinear) == static_cast<int>(s::Activation::Linear) &&
                  static_cast<int>(Activation::kRelu) == static_cast<int>(s::Activation::Relu) &&
                  s::Activation::MAX == s::Activation::Relu,
              "internal::Activation mirrors schema::Activation");
static_assert(static_cast<int>(Strategy::kJoint) == static_cast<int>(s::Strategy::Joint) &&
                  static_cast<int>(Strategy::kIndependent) == static_cast<int>(s::Strategy::Independent) &&
                  static_cast<int>(Strategy::kIterative) == static_cast<int>(s::Strategy::Iterative) &&
                  s::Strategy::MAX == s::Strategy::Iterative,
              "trajcast::Strategy mirrors schema::Strategy");
static_assert(static_cast<int>(WeightLayout::kPlain) == static_cast<int>(s::WeightLayout::Plain) &&
                  static_cast<int>(WeightLayout::kBlocked16) == static_cast<int>(s::WeightLayout::Blocked16) &&
                  s::WeightLayout::MAX == s::WeightLayout::Blocked16,
              "internal::WeightLayout mirrors schema::WeightLayout");
static_assert(static_cast<int>(WeightType::kFloat32) == static_cast<int>(s::WeightType::Float32) &&
                  static_cast<int>(WeightType::kFloat16) == static_cast<int>(s::WeightType::Float16) &&
                  static_cast<int>(WeightType::kInt8) == static_cast<int>(s::WeightType::Int8) &&
                  s::WeightType::MAX == s::WeightType::Int8,
              "trajcast::WeightType mirrors schema::WeightType");
using FloatVector = ::flatbuffers::Vector<float>;

bool AllFinite(const FloatVector* v) {
  const float* p = v->data();
  for (uint32_t i = 0, n = v->size(); i < n; ++i) {
    if (!std::isfinite(p[i])) return false;
  }
  return true;
}

// A [n] vector with finite values (and positive ones when `positive`); absent means default.
Status CheckStats(const FloatVector* v, uint32_t n, bool positive) {
  if (v == nullptr) return Status::kOk;
  if (v->size() != n) return Status::kModelBadShape;
  if (!AllFinite(v)) return Status::kModelNonFinite;
  for (uint32_t i = 0; positive && i < n; ++i) {
    if (!(v->Get(i) > 0.0f)) return Status::kModelBadShape;
  }
  return Status::kOk;
}

// Schema 1.3 input_features: absent or empty = [X, Y] (2 channels); [X, Y, BoxWidth, BoxHeight]
// = 4; any other list is refused.
Status InputChannels(const s::Model* m, uint32_t* channels) {
  const auto* f = m->input_features();
  *channels = 2;
  if (f == nullptr || f->size() == 0) return Status::kOk;
  using F = s::InputFeature;
  const F xy[] = {F::X, F::Y}, box[] = {F::X, F::Y, F::BoxWidth, F::BoxHeight};
  auto is = [f](const F* want, uint32_t n) {
    if (f->size() != n) return false;
    for (uint32_t i = 0; i < n; ++i) {
      if (f->Get(i) != want[i]) return false;
    }
    return true;
  };
  if (is(xy, 2)) return Status::kOk;
  if (is(box, 4)) {
    *channels = 4;
    return Status::kOk;
  }
  return Status::kModelBadShape;
}

Status CheckWeights(const FloatVector* weights, const FloatVector* bias, uint64_t weight_count,
                    uint32_t bias_count) {
  if (weights == nullptr || bias == nullptr) return Status::kModelBadShape;
  if (weights->size() != weight_count || bias->size() != bias_count) return Status::kModelBadShape;
  if (!AllFinite(weights) || !AllFinite(bias)) return Status::kModelNonFinite;
  return Status::kOk;
}

bool AllFiniteHalf(const ::flatbuffers::Vector<uint16_t>* v) {
  const uint16_t* p = v->data();
  for (uint32_t i = 0, n = v->size(); i < n; ++i) {
    if ((p[i] & 0x7c00u) == 0x7c00u) return false;  // exponent all ones: infinity or NaN
  }
  return true;
}

// Schema 1.2: a weight layout this runtime reads; Blocked16 needs whole 16-channel blocks.
Status CheckLayout(s::WeightLayout layout, uint32_t out_channels) {
  switch (layout) {
    case s::WeightLayout::Plain: return Status::kOk;
    case s::WeightLayout::Blocked16: return out_channels % kLayoutBlock == 0 ? Status::kOk : Status::kModelBadShape;
    default: return Status::kModelUnsupported;
  }
}

// FoldedConvPool (schema 1.1): shapes, index ranges, weight counts and finiteness.
Status CheckFolded(const s::FoldedConvPool* f, uint32_t alpha, uint32_t channels) {
  if (f->steps() != alpha || f->in_channels() != channels) return Status::kModelBadShape;
  if (f->out_channels() == 0 || f->window() == 0 || f->window_left() >= f->window()) return Status::kModelBadShape;
  if (f->out_channels() > kMaxChannels || f->window() > kMaxWindow) return Status::kModelTooLarge;
  const auto* ks = f->kernel_of_step();
  const auto* bias = f->bias();
  if (ks == nullptr || bias == nullptr || ks->size() != alpha) return Status::kModelBadShape;
  if (bias->size() == 0 || bias->size() % f->out_channels() != 0) return Status::kModelBadShape;
  const uint32_t num_kernels = bias->size() / f->out_channels();
  if (num_kernels > alpha) return Status::kModelBadShape;  // at most one kernel per position
  for (uint32_t k : *ks) {
    if (k >= num_kernels) return Status::kModelBadShape;
  }
  TRAJCAST_RETURN_IF_ERROR(CheckLayout(f->weight_layout(), f->out_channels()));
  const uint64_t count = uint64_t{num_kernels} * f->window() * f->in_channels() * f->out_channels();
  if (!AllFinite(bias)) return Status::kModelNonFinite;
  // Exactly the weight vector weight_type names (scales only with Int8).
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
    case s::WeightType::Int8:  // schema 1.4; q = -128 has no symmetric partner: refused
      if (f->kernels_i8() == nullptr || f->kernels_i8()->size() != count) return Status::kModelBadShape;
      if (f->kernel_scales()->size() != bias->size()) return Status::kModelBadShape;
      for (int8_t q : *f->kernels_i8()) {
        if (q == -128) return Status::kModelBadShape;
      }
      if (!AllFinite(f->kernel_scales())) return Status::kModelNonFinite;
      for (float s : *f->kernel_scales()) {
        if (s < 0.0f) return Status::kModelBadShape;
      }
      return Status::kOk;
    default:
      return Status::kModelUnsupported;
  }
}

// Exactly the weight vector weight_type names: float32 weights, or (schema 1.5) binary16.
Status CheckDenseWeights(const s::Dense* d, uint64_t count) {
  switch (d->weight_type()) {
    case s::WeightType::Float32:
      if (d->weights_f16() != nullptr) return Status::kModelBadShape;
      return CheckWeights(d->weights(), d->bias(), count, d->out_features());
    case s::WeightType::Float16: {
      const auto* w = d->weights_f16();
      if (w == nullptr || d->weights() != nullptr || d->bias() == nullptr) return Status::kModelBadShape;
      if (w->size() != count || d->bias()->size() != d->out_features()) return Status::kModelBadShape;
      return AllFiniteHalf(w) && AllFinite(d->bias()) ? Status::kOk : Status::kModelNonFinite;
    }
    default:  // Int8 is not defined for Dense; anything else is from a newer schema
      return Status::kModelUnsupported;
  }
}

Status CheckActivation(s::Activation a) {
  return (a == s::Activation::Linear || a == s::Activation::Relu) ? Status::kOk : Status::kModelUnsupported;
}

// Walks one network: Conv1D* -> GlobalMaxPool1D -> Dense* or FoldedConvPool -> Dense*, input
// [alpha][channels], output [output_steps][2]. Each op's prepare step gives its output size.
Status CheckNetwork(const s::Network* net, uint32_t alpha, uint32_t channels, size_t* activation_floats,
                    uint32_t* num_layers, bool* has_conv) {
  const auto* layers = net->layers();
  if (layers == nullptr || layers->size() == 0) return Status::kModelBadShape;
  if (layers->size() > kMaxLayersPerNetwork) return Status::kModelTooLarge;
  bool pooled = false;
  uint32_t width = channels;  // channels before the pool, features after
  size_t largest = static_cast<size_t>(alpha) * channels;
  for (const s::Layer* layer : *layers) {
    // The verifier accepts a union type whose table is absent; the accessors then return null.
    if (layer->op() == nullptr) return Status::kModelCorrupt;
    switch (layer->op_type()) {
      case s::LayerOp::Conv1D: {
        const s::Conv1D* c = layer->op_as_Conv1D();
        if (pooled || c->in_channels() != width) return Status::kModelBadShape;
        if (c->out_channels() == 0 || c->kernel_size() == 0) return Status::kModelBadShape;
        if (c->out_channels() > kMaxChannels || c->kernel_size() > kMaxKernelSize) return Status::kModelTooLarge;
        TRAJCAST_RETURN_IF_ERROR(CheckActivation(c->activation()));
        const uint64_t count = static_cast<uint64_t>(c->out_channels()) * c->kernel_size() * c->in_channels();
        TRAJCAST_RETURN_IF_ERROR(CheckLayout(c->weight_layout(), c->out_channels()));
        TRAJCAST_RETURN_IF_ERROR(CheckWeights(c->weights(), c->bias(), count, c->out_channels()));
        width = c->out_channels();
        const size_t floats = PrepareConv1D(alpha, c->in_channels(), width, c->kernel_size()).output_floats;
        if (floats > largest) largest = floats;
        *has_conv = true;
        break;
      }
      case s::LayerOp::FoldedConvPool: {
        const s::FoldedConvPool* f = layer->op_as_FoldedConvPool();
        if (pooled || width != channels) return Status::kModelBadShape;  // only as the first op
        TRAJCAST_RETURN_IF_ERROR(CheckFolded(f, alpha, channels));
        pooled = true;
        width = f->out_channels();
        const size_t floats =
            PrepareFolded(alpha, f->in_channels(), width, f->window(), f->window_left()).output_floats;
        if (floats > largest) largest = floats;
        break;
      }
      case s::LayerOp::GlobalMaxPool1D:
        if (pooled) return Status::kModelBadShape;
        pooled = true;
        break;
      case s::LayerOp::Dense: {
        const s::Dense* d = layer->op_as_Dense();
        if (!pooled || d->in_features() != width) return Status::kModelBadShape;
        if (d->out_features() == 0) return Status::kModelBadShape;
        if (d->out_features() > kMaxChannels) return Status::kModelTooLarge;
        TRAJCAST_RETURN_IF_ERROR(CheckActivation(d->activation()));
        const uint64_t count = static_cast<uint64_t>(d->out_features()) * d->in_features();
        TRAJCAST_RETURN_IF_ERROR(CheckDenseWeights(d, count));
        width = d->out_features();
        const size_t floats = PrepareDense(d->in_features(), width).output_floats;
        if (floats > largest) largest = floats;
        break;
      }
      default:
        return Status::kModelUnsupported;  // NONE, or a member from a newer schema
    }
  }
  if (!pooled || width != 2 * net->output_steps()) return Status::kModelBadShape;
  if (largest > *activation_floats) *activation_floats = largest;
  *num_layers += layers->size();
  return Status::kOk;
}

// Each strategy's rule for how networks cover horizon steps [0, horizon).
Status CheckStrategy(const s::Model* m, uint32_t horizon) {
  const auto* nets = m->networks();
  const uint32_t n = nets->size();
  switch (m->strategy()) {
    case s::Strategy::Joint:
      if (n != 1 || nets->Get(0)->first_step() != 0 || nets->Get(0)->output_steps() != horizon) {
        return Status::kModelBadStrategy;
      }
      return Status::kOk;
    case s::Strategy::Iterative:
      if (n != 1 || nets->Get(0)->first_step() != 0 || nets->Get(0)->output_steps() != 1) {
        return Status::kModelBadStrategy;
      }
      return Status::kOk;
    case s::Strategy::Independent: {
      uint32_t next = 0;  // blocks in order, no gaps, no overlaps
      for (const s::Network* net : *nets) {
        if (net->output_steps() == 0 || net->first_step() != next) return Status::kModelBadStrategy;
        if (net->output_steps() > horizon - next) return Status::kModelBadStrategy;
        next += net->output_steps();
      }
      return next == horizon ? Status::kOk : Status::kModelBadStrategy;
    }
    default:
      return Status::kModelUnsupported;
  }
}

s::Activation Act(const s::Layer* layer) {
  if (const auto* c = layer->op_as_Conv1D()) return c->activation();
  if (const auto* d = layer->op_as_Dense()) return d->activation();
  return s::Activation::Linear;
}

}  // namespace

Status CheckModel(const uint8_t* model, size_t model_size, ModelSizes* sizes) {
  if (sizes == nullptr) return Status::kInvalidArgument;
  if (model_size == 0) return Status::kModelEmpty;
  if (model == nullptr) return Status::kInvalidArgument;
  if (reinterpret_cast<uintptr_t>(model) % kModelAlignment != 0) return Status::kModelMisaligned;
  // The identifier sits after the 4-byte root offset; shorter buffers cannot hold a model at all.
  if (model_size < 8) return Status::kModelCorrupt;
  if (!s::ModelBufferHasIdentifier(model)) return Status::kModelWrongIdentifier;
  ::flatbuffers::Verifier verifier(model, model_size, /*max_depth=*/16, /*max_tables=*/100000);
  if (!s::VerifyModelBuffer(verifier)) return Status::kModelCorrupt;

  const s::Model* m = s::GetModel(model);
  if (m->schema_major() != kSchemaMajor) return Status::kModelWrongVersion;
  const uint32_t alpha = m->alpha();
  if (alpha == 0 || m->beta() <= alpha) return Status::kModelBadShape;
  if (alpha > kMaxAlpha || m->beta() - alpha > kMaxHorizon) return Status::kModelTooLarge;
  const auto* nets = m->networks();
  if (nets == nullptr || nets->size() == 0) return Status::kModelBadStrategy;
  if (nets->size() > kMaxNetworks) return Status::kModelTooLarge;
  TRAJCAST_RETURN_IF_ERROR(CheckStrategy(m, m->beta() - alpha));

  ModelSizes out{};
  out.num_networks = nets->size();
  out.alpha = alpha;
  TRAJCAST_RETURN_IF_ERROR(InputChannels(m, &out.input_channels));
  // The rollout appends predicted positions only: it has no box for the steps it adds.
  if (out.input_channels != 2 && m->strategy() == s::Strategy::Iterative) return Status::kModelBadStrategy;
  bool has_conv = false;
  for (const s::Network* net : *nets) {
    TRAJCAST_RETURN_IF_ERROR(
        CheckNetwork(net, alpha, out.input_channels, &out.activation_floats, &out.num_layers, &has_conv));
  }
  out.all_folded = !has_conv;
  if (const s::Normalization* norm = m->normalization()) {
    TRAJCAST_RETURN_IF_ERROR(CheckStats(norm->input_mean(), out.input_channels, false));
    TRAJCAST_RETURN_IF_ERROR(CheckStats(norm->input_std(), out.input_channels, true));
    TRAJCAST_RETURN_IF_ERROR(CheckStats(norm->output_mean(), 2, false));
    TRAJCAST_RETURN_IF_ERROR(CheckStats(norm->output_std(), 2, true));
    switch (norm->residual_base()) {
      case s::ResidualBase::None:
        break;
      case s::ResidualBase::ConstantVelocity:
        if (norm->velocity_span() == 0 || norm->velocity_span() > alpha - 1) return Status::kModelBadShape;
        break;
      default:
        return Status::kModelUnsupported;
    }
  }
  PlanScratch(&out);
  out.stored_scratch = m->scratch_arena_bytes();
  *sizes = out;
  return Status::kOk;
}

namespace {
// ModelInfo::weights is the least precise type of any op: Int8 < Float16 < Float32 in precision,
// the enum values run the other way.
void LowerWeights(WeightType type, ModelInfo* info) {
  if (static_cast<uint8_t>(type) > static_cast<uint8_t>(info->weights)) info->weights = type;
}
}  // namespace

void BuildPlan(const uint8_t* model, const ModelSizes& sizes, Plan* plan, NetworkPlan* networks,
               LayerPlan* layers) {
  const s::Model* m = s::GetModel(model);
  plan->info.alpha = m->alpha();
  plan->info.beta = m->beta();
  plan->info.horizon = m->beta() - m->alpha();
  plan->info.strategy = static_cast<Strategy>(m->strategy());
  plan->info.num_networks = sizes.num_networks;
  plan->info.scratch_arena_bytes = sizes.scratch_bytes;
  plan->info.folded = sizes.all_folded;
  plan->info.batch_capacity = sizes.batch;
  plan->info.input_channels = sizes.input_channels;
  plan->info.weights = WeightType::kFloat32;  // lowered below by any fp16 or int8 op
  plan->input_channels = sizes.input_channels;

  const s::Normalization* norm = m->normalization();
  plan->relative_to_last = norm != nullptr && norm->relative_to_last();
  auto stats = [](const FloatVector* v, uint32_t n, float fallback, float* dst) {
    for (uint32_t i = 0; i < n; ++i) dst[i] = v ? v->Get(i) : fallback;
  };
  const uint32_t channels = sizes.input_channels;
  stats(norm ? norm->input_mean() : nullptr, channels, 0.0f, plan->input_mean);
  stats(norm ? norm->input_std() : nullptr, channels, 1.0f, plan->input_std);
  stats(norm ? norm->output_mean() : nullptr, 2, 0.0f, plan->output_mean);
  stats(norm ? norm->output_std() : nullptr, 2, 1.0f, plan->output_std);
  plan->residual = norm != nullptr && norm->residual_base() == s::ResidualBase::ConstantVelocity
                       ? Residual::kConstantVelocity
                       : Residual::kNone;
  plan->velocity_span = norm != nullptr ? norm->velocity_span() : 1;

  uint32_t layer_index = 0;
  for (uint32_t n = 0; n < sizes.num_networks; ++n) {
    const s::Network* net = m->networks()->Get(n);
    networks[n] = NetworkPlan{net->first_step(), net->output_steps(), layer_index, net->layers()->size(), 0};
    uint32_t width = sizes.input_channels;
    for (const s::Layer* layer : *net->layers()) {
      LayerPlan& lp = layers[layer_index++];
      lp = LayerPlan{};
      lp.activation = static_cast<Activation>(Act(layer));
      if (const auto* c = layer->op_as_Conv1D()) {
        lp.kind = OpKind::kConv1D;
        lp.in = c->in_channels();
        lp.out = c->out_channels();
        lp.kernel_size = c->kernel_size();
        lp.layout = static_cast<WeightLayout>(c->weight_layout());
        lp.weights = c->weights()->data();
        lp.bias = c->bias()->data();
        lp.multiply_adds = PrepareConv1D(m->alpha(), lp.in, lp.out, lp.kernel_size).multiply_adds;
      } else if (const auto* d = layer->op_as_Dense()) {
        lp.kind = OpKind::kDense;
        lp.in = d->in_features();
        lp.out = d->out_features();
        lp.weights = d->weights() ? d->weights()->data() : nullptr;
        lp.weights_f16 = d->weights_f16() ? d->weights_f16()->data() : nullptr;  // schema 1.5
        lp.bias = d->bias()->data();
        lp.multiply_adds = PrepareDense(lp.in, lp.out).multiply_adds;
        LowerWeights(static_cast<WeightType>(d->weight_type()), &plan->info);
      } else if (const auto* f = layer->op_as_FoldedConvPool()) {
        lp.kind = OpKind::kFoldedConvPool;
        lp.in = f->in_channels();
        lp.out = f->out_channels();
        lp.window = f->window();
        lp.window_left = f->window_left();
        lp.kernel_of_step = f->kernel_of_step()->data();
        lp.weights = f->kernels() ? f->kernels()->data() : nullptr;
        lp.weights_f16 = f->kernels_f16() ? f->kernels_f16()->data() : nullptr;
        lp.weights_i8 = f->kernels_i8() ? f->kernels_i8()->data() : nullptr;
        lp.scales = f->kernel_scales() ? f->kernel_scales()->data() : nullptr;
        lp.bias = f->bias()->data();
        lp.num_kernels = f->bias()->size() / lp.out;
        lp.layout = static_cast<WeightLayout>(f->weight_layout());
        LowerWeights(static_cast<WeightType>(f->weight_type()), &plan->info);
        lp.multiply_adds = PrepareFolded(m->alpha(), lp.in, lp.out, lp.window, lp.window_left).multiply_adds;
      } else {
        lp.kind = OpKind::kGlobalMaxPool1D;
        lp.in = width;
        lp.out = width;
        lp.multiply_adds = PrepareGlobalMaxPool(m->alpha(), width).multiply_adds;
      }
      networks[n].multiply_adds += lp.multiply_adds;
      width = lp.out;
    }
  }
  plan->networks = networks;
  plan->layers = layers;
  plan->num_layers = sizes.num_layers;
  plan->kernels = nullptr;  // BindKernels
  plan->activation_floats = sizes.activation_floats;
  plan->batch = sizes.batch;
}

}  // namespace trajcast::internal
