#include "formats/model_file.h"

#include <stdexcept>

#include "trajcast/planning.h"
#include "trajcast/status.h"
#include "trajcast_model_generated.h"

namespace trajcast::formats {

namespace {
namespace sc = ::trajcast::schema;
constexpr int Int(sc::Activation a) { return static_cast<int>(a); }
constexpr int Int(sc::Strategy a) { return static_cast<int>(a); }
}  // namespace
static_assert(static_cast<int>(Activation::kLinear) == Int(sc::Activation::Linear) &&
                  static_cast<int>(Activation::kRelu) == Int(sc::Activation::Relu) &&
                  sc::Activation::MAX == sc::Activation::Relu,
              "formats::Activation mirrors the schema's");
static_assert(static_cast<int>(Strategy::kJoint) == Int(sc::Strategy::Joint) &&
                  static_cast<int>(Strategy::kIndependent) == Int(sc::Strategy::Independent) &&
                  static_cast<int>(Strategy::kIterative) == Int(sc::Strategy::Iterative) &&
                  sc::Strategy::MAX == sc::Strategy::Iterative,
              "trajcast::Strategy mirrors the schema's");
static_assert(static_cast<int>(WeightLayout::kPlain) == static_cast<int>(sc::WeightLayout::Plain) &&
                  static_cast<int>(WeightLayout::kBlocked16) == static_cast<int>(sc::WeightLayout::Blocked16) &&
                  static_cast<int>(WeightLayout::kTapPairs4) == static_cast<int>(sc::WeightLayout::TapPairs4) &&
                  sc::WeightLayout::MAX == sc::WeightLayout::TapPairs4,
              "formats::WeightLayout mirrors the schema's");
static_assert(static_cast<int>(WeightType::kFloat32) == static_cast<int>(sc::WeightType::Float32) &&
                  static_cast<int>(WeightType::kFloat16) == static_cast<int>(sc::WeightType::Float16) &&
                  static_cast<int>(WeightType::kInt8) == static_cast<int>(sc::WeightType::Int8) &&
                  sc::WeightType::MAX == sc::WeightType::Int8,
              "formats::WeightType mirrors the schema's");
static_assert(static_cast<int>(InputFeature::kX) == static_cast<int>(sc::InputFeature::X) &&
                  static_cast<int>(InputFeature::kY) == static_cast<int>(sc::InputFeature::Y) &&
                  static_cast<int>(InputFeature::kBoxWidth) == static_cast<int>(sc::InputFeature::BoxWidth) &&
                  static_cast<int>(InputFeature::kBoxHeight) == static_cast<int>(sc::InputFeature::BoxHeight) &&
                  sc::InputFeature::MAX == sc::InputFeature::BoxHeight,
              "formats::InputFeature mirrors the schema's");

const char* ActivationName(Activation a) { return a == Activation::kRelu ? "relu" : "linear"; }

const char* StrategyName(Strategy s) {
  switch (s) {
    case Strategy::kJoint: return "joint";
    case Strategy::kIndependent: return "independent";
    case Strategy::kIterative: return "iterative";
  }
  return "unknown";
}

Activation ParseActivation(const std::string& name) {
  if (name == "linear") return Activation::kLinear;
  if (name == "relu") return Activation::kRelu;
  throw std::runtime_error("unknown activation '" + name + "' (linear, relu)");
}

Strategy ParseStrategy(const std::string& name) {
  for (Strategy s : {Strategy::kJoint, Strategy::kIndependent, Strategy::kIterative}) {
    if (name == StrategyName(s)) return s;
  }
  throw std::runtime_error("unknown strategy '" + name + "' (joint, independent, iterative)");
}

namespace fb = ::flatbuffers;
namespace s = ::trajcast::schema;

namespace {

fb::Offset<s::Layer> SerializeLayer(fb::FlatBufferBuilder& b, const LayerSpec& l) {
  const auto act = static_cast<s::Activation>(l.activation);
  switch (l.kind) {
    case LayerKind::kConv1D: {
      auto w = b.CreateVector(l.weights);
      auto bias = b.CreateVector(l.bias);
      auto op = s::CreateConv1D(b, l.in, l.out, l.kernel_size, act, w, bias,
                                static_cast<s::WeightLayout>(l.weight_layout));
      return s::CreateLayer(b, s::LayerOp::Conv1D, op.Union());
    }
    case LayerKind::kDense: {  // float32 weights, binary16, or (schema 1.6) int8 with per-output scales
      fb::Offset<fb::Vector<float>> w;
      fb::Offset<fb::Vector<uint16_t>> w16;
      fb::Offset<fb::Vector<int8_t>> w8;
      fb::Offset<fb::Vector<float>> scales;
      if (l.weight_type == WeightType::kFloat16) {
        w16 = b.CreateVector(l.weights_f16);
      } else if (l.weight_type == WeightType::kInt8) {
        w8 = b.CreateVector(l.weights_i8);
        scales = b.CreateVector(l.weight_scales);
      } else {
        w = b.CreateVector(l.weights);
      }
      auto bias = b.CreateVector(l.bias);
      auto op = s::CreateDense(b, l.in, l.out, act, w, bias, static_cast<s::WeightType>(l.weight_type), w16, w8,
                               scales);
      return s::CreateLayer(b, s::LayerOp::Dense, op.Union());
    }
    case LayerKind::kGlobalMaxPool1D: {
      auto op = s::CreateGlobalMaxPool1D(b);
      return s::CreateLayer(b, s::LayerOp::GlobalMaxPool1D, op.Union());
    }
    case LayerKind::kFlatten: {
      auto op = s::CreateFlatten(b);
      return s::CreateLayer(b, s::LayerOp::Flatten, op.Union());
    }
    case LayerKind::kFoldedConvPool: {
      auto steps = b.CreateVector(l.kernel_of_step);
      fb::Offset<fb::Vector<float>> w32;
      fb::Offset<fb::Vector<uint16_t>> w16;
      fb::Offset<fb::Vector<int8_t>> w8;
      fb::Offset<fb::Vector<float>> scales;
      if (l.weight_type == WeightType::kFloat16) {
        w16 = b.CreateVector(l.weights_f16);
      } else if (l.weight_type == WeightType::kInt8) {
        w8 = b.CreateVector(l.weights_i8);
        scales = b.CreateVector(l.weight_scales);
      } else {
        w32 = b.CreateVector(l.weights);
      }
      auto bias = b.CreateVector(l.bias);
      fb::Offset<fb::Vector<uint32_t>> first_tap, first_row;  // schema 1.7, trimmed kernels only
      if (!l.kernel_first_row.empty()) {
        first_tap = b.CreateVector(l.kernel_first_tap);
        first_row = b.CreateVector(l.kernel_first_row);
      }
      auto op = s::CreateFoldedConvPool(b, l.steps, l.in, l.out, l.window, l.window_left, steps,
                                        static_cast<s::WeightType>(l.weight_type), w32, w16, bias,
                                        static_cast<s::WeightLayout>(l.weight_layout), w8, scales, first_tap,
                                        first_row);
      return s::CreateLayer(b, s::LayerOp::FoldedConvPool, op.Union());
    }
  }
  throw std::runtime_error("unknown layer kind");
}

std::vector<uint8_t> Serialize(const ModelSpec& spec, uint64_t scratch_bytes) {
  fb::FlatBufferBuilder b(1 << 16);
  std::vector<fb::Offset<s::Network>> networks;
  for (const NetworkSpec& n : spec.networks) {
    std::vector<fb::Offset<s::Layer>> layers;
    for (const LayerSpec& l : n.layers) {
      layers.push_back(SerializeLayer(b, l));
    }
    networks.push_back(s::CreateNetwork(b, n.first_step, n.output_steps, b.CreateVector(layers)));
  }
  const NormalizationSpec& ns = spec.normalization;
  auto norm = s::CreateNormalization(
      b, ns.relative_to_last, b.CreateVector(ns.input_mean), b.CreateVector(ns.input_std),
      b.CreateVector(ns.output_mean.data(), 2), b.CreateVector(ns.output_std.data(), 2),
      static_cast<s::ResidualBase>(ns.residual_base), ns.velocity_span);
  const ProvenanceSpec& ps = spec.provenance;
  std::vector<fb::Offset<s::Metric>> metrics;
  for (const auto& [name, value] : ps.metrics) metrics.push_back(s::CreateMetric(b, b.CreateString(name), value));
  auto prov = s::CreateProvenance(b, b.CreateString(ps.tool_version), b.CreateString(ps.created_utc),
                                  b.CreateString(ps.training_data_sha256), b.CreateString(ps.method),
                                  b.CreateString(ps.settings_json), b.CreateVectorOfSortedTables(&metrics));
  fb::Offset<fb::Vector<s::InputFeature>> features = 0;  // absent when empty: [X, Y]
  if (!spec.input_features.empty()) {
    std::vector<s::InputFeature> f;
    for (InputFeature x : spec.input_features) f.push_back(static_cast<s::InputFeature>(x));
    features = b.CreateVector(f);
  }
  auto model = s::CreateModel(b, spec.schema_major, spec.schema_minor, spec.alpha, spec.beta,
                              static_cast<s::Strategy>(spec.strategy), b.CreateVector(networks), norm,
                              scratch_bytes, prov, features, spec.ensemble_size, spec.layer_batch);
  s::FinishModelBuffer(b, model);
  return std::vector<uint8_t>(b.GetBufferPointer(), b.GetBufferPointer() + b.GetSize());
}

template <typename T>
std::vector<float> Floats(const fb::Vector<T>* v) {
  return v ? std::vector<float>(v->begin(), v->end()) : std::vector<float>();
}

std::string Str(const fb::String* str) { return str ? str->str() : std::string(); }

}  // namespace

std::vector<uint8_t> BuildModelFile(const ModelSpec& spec, std::optional<uint64_t> force_scratch_bytes) {
  if (force_scratch_bytes) return Serialize(spec, *force_scratch_bytes);
  std::vector<uint8_t> draft = Serialize(spec, 0);
  uint64_t scratch = 0;
  const Status st = planning::PlanScratchBytes(draft.data(), draft.size(), &scratch);
  if (st != Status::kOk) {
    throw std::runtime_error(std::string("the runtime rejects this model: ") + StatusName(st));
  }
  return Serialize(spec, scratch);
}

namespace {

// The bytes as a structurally valid model file (FlatBuffers verifier), or std::runtime_error.
const s::Model* VerifiedModel(const uint8_t* bytes, size_t size) {
  if (size == 0) throw std::runtime_error("empty model file");
  // The identifier sits after the 4-byte root offset: fewer than 8 bytes cannot hold one.
  if (size < 8) throw std::runtime_error("not a trajcast model file (" + std::to_string(size) + " bytes)");
  if (!s::ModelBufferHasIdentifier(bytes)) {
    throw std::runtime_error("not a trajcast model file (identifier is not \"TCM1\")");
  }
  fb::Verifier verifier(bytes, size);
  if (!s::VerifyModelBuffer(verifier)) throw std::runtime_error("corrupt model file (FlatBuffers verifier failed)");
  return s::GetModel(bytes);
}

ProvenanceSpec ProvenanceOf(const s::Model* m) {
  ProvenanceSpec spec;
  if (const s::Provenance* p = m->provenance()) {
    spec.tool_version = Str(p->tool_version());
    spec.created_utc = Str(p->created_utc());
    spec.training_data_sha256 = Str(p->training_data_sha256());
    spec.method = Str(p->method());
    spec.settings_json = Str(p->settings_json());
    if (p->metrics()) {
      for (const s::Metric* mt : *p->metrics()) spec.metrics.emplace_back(Str(mt->name()), mt->value());
    }
  }
  return spec;
}

LayerSpec ParseDense(const s::Dense* d) {
  LayerSpec ls;
  ls.kind = LayerKind::kDense;
  ls.in = d->in_features();
  ls.out = d->out_features();
  ls.activation = static_cast<Activation>(d->activation());
  ls.weight_type = static_cast<WeightType>(d->weight_type());
  if (ls.weight_type != WeightType::kFloat32 && ls.weight_type != WeightType::kFloat16 &&
      ls.weight_type != WeightType::kInt8)
    throw std::runtime_error("model file's Dense has a weight_type other than float32, float16 or int8");
  const int vectors = (d->weights() != nullptr) + (d->weights_f16() != nullptr) + (d->weights_i8() != nullptr);
  const bool type_matches = ls.weight_type == WeightType::kFloat16 ? d->weights_f16() != nullptr
                            : ls.weight_type == WeightType::kInt8  ? d->weights_i8() != nullptr
                                                                   : d->weights() != nullptr;
  if (vectors != 1 || !type_matches || (d->weight_scales() != nullptr) != (ls.weight_type == WeightType::kInt8))
    throw std::runtime_error("model file's Dense must hold exactly the weight vector its weight_type names");
  ls.weights = Floats(d->weights());
  if (d->weights_f16()) ls.weights_f16.assign(d->weights_f16()->begin(), d->weights_f16()->end());
  if (d->weights_i8()) ls.weights_i8.assign(d->weights_i8()->begin(), d->weights_i8()->end());
  ls.weight_scales = Floats(d->weight_scales());
  ls.bias = Floats(d->bias());
  return ls;
}

LayerSpec ParseFolded(const s::FoldedConvPool* f) {
  LayerSpec ls;
  ls.kind = LayerKind::kFoldedConvPool;
  ls.steps = f->steps();
  ls.in = f->in_channels();
  ls.out = f->out_channels();
  ls.window = f->window();
  ls.window_left = f->window_left();
  if (f->kernel_of_step()) ls.kernel_of_step.assign(f->kernel_of_step()->begin(), f->kernel_of_step()->end());
  ls.weight_type = static_cast<WeightType>(f->weight_type());
  // One weight vector, the one weight_type names (what the runtime's check requires too).
  const int vectors = (f->kernels() != nullptr) + (f->kernels_f16() != nullptr) + (f->kernels_i8() != nullptr);
  if (vectors != 1) {
    throw std::runtime_error("model file's FoldedConvPool holds " +
                             std::string(vectors == 0 ? "no kernels" : "more than one kernel vector") +
                             " (exactly one of kernels, kernels_f16, kernels_i8 is allowed)");
  }
  const bool type_matches = ls.weight_type == WeightType::kFloat16 ? f->kernels_f16() != nullptr
                            : ls.weight_type == WeightType::kInt8  ? f->kernels_i8() != nullptr
                            : ls.weight_type == WeightType::kFloat32 ? f->kernels() != nullptr
                                                                     : false;
  if (!type_matches) {
    throw std::runtime_error("model file's FoldedConvPool weight_type does not match its kernel vector");
  }
  if ((f->kernel_scales() != nullptr) != (ls.weight_type == WeightType::kInt8)) {
    throw std::runtime_error("model file's FoldedConvPool has kernel_scales without int8 kernels, or int8 "
                             "kernels without kernel_scales");
  }
  ls.weights = Floats(f->kernels());
  if (f->kernels_f16()) ls.weights_f16.assign(f->kernels_f16()->begin(), f->kernels_f16()->end());
  if (f->kernels_i8()) ls.weights_i8.assign(f->kernels_i8()->begin(), f->kernels_i8()->end());
  ls.weight_scales = Floats(f->kernel_scales());
  ls.bias = Floats(f->bias());
  ls.weight_layout = static_cast<WeightLayout>(f->weight_layout());
  if ((f->kernel_first_tap() != nullptr) != (f->kernel_first_row() != nullptr)) {
    throw std::runtime_error("model file's FoldedConvPool has only one of kernel_first_tap and kernel_first_row "
                             "(trimmed kernels need both)");
  }
  if (f->kernel_first_tap()) {
    ls.kernel_first_tap.assign(f->kernel_first_tap()->begin(), f->kernel_first_tap()->end());
    ls.kernel_first_row.assign(f->kernel_first_row()->begin(), f->kernel_first_row()->end());
  }
  return ls;
}

LayerSpec ParseLayer(const s::Layer* l) {
  if (const auto* d = l->op_as_Dense()) return ParseDense(d);
  if (const auto* f = l->op_as_FoldedConvPool()) return ParseFolded(f);
  LayerSpec ls;
  if (const auto* c = l->op_as_Conv1D()) {
    ls.kind = LayerKind::kConv1D;
    ls.in = c->in_channels();
    ls.out = c->out_channels();
    ls.kernel_size = c->kernel_size();
    ls.activation = static_cast<Activation>(c->activation());
    ls.weights = Floats(c->weights());
    ls.bias = Floats(c->bias());
    ls.weight_layout = static_cast<WeightLayout>(c->weight_layout());
  } else if (l->op_as_GlobalMaxPool1D()) {
    ls.kind = LayerKind::kGlobalMaxPool1D;
  } else if (l->op_as_Flatten()) {
    ls.kind = LayerKind::kFlatten;
  } else {
    throw std::runtime_error("model file holds a layer type this tool does not know");
  }
  return ls;
}

}  // namespace

ProvenanceSpec ReadProvenance(const uint8_t* bytes, size_t size) { return ProvenanceOf(VerifiedModel(bytes, size)); }

ModelSpec ParseModelFile(const std::vector<uint8_t>& bytes) {
  const s::Model* m = VerifiedModel(bytes.data(), bytes.size());
  ModelSpec spec;
  spec.schema_major = m->schema_major();
  spec.schema_minor = m->schema_minor();
  spec.alpha = m->alpha();
  spec.beta = m->beta();
  spec.strategy = static_cast<Strategy>(m->strategy());
  spec.scratch_arena_bytes = m->scratch_arena_bytes();
  spec.ensemble_size = m->ensemble_size() == 0 ? 1 : m->ensemble_size();
  spec.layer_batch = m->layer_batch();
  if (m->networks()) {
    for (const s::Network* n : *m->networks()) {
      NetworkSpec ns;
      ns.first_step = n->first_step();
      ns.output_steps = n->output_steps();
      if (n->layers()) {
        for (const s::Layer* l : *n->layers()) {
          ns.layers.push_back(ParseLayer(l));
        }
      }
      spec.networks.push_back(std::move(ns));
    }
  }
  if (const s::Normalization* n = m->normalization()) {
    auto copy2 = [](const fb::Vector<float>* v, std::array<float, 2>& dst) {
      if (v && v->size() == 2) dst = {v->Get(0), v->Get(1)};
    };
    // Input statistics: one per input feature, kept whatever their count (the runtime checks it).
    auto copy_all = [](const fb::Vector<float>* v, std::vector<float>& dst) {
      if (v) dst.assign(v->begin(), v->end());
    };
    spec.normalization.relative_to_last = n->relative_to_last();
    copy_all(n->input_mean(), spec.normalization.input_mean);
    copy_all(n->input_std(), spec.normalization.input_std);
    copy2(n->output_mean(), spec.normalization.output_mean);
    copy2(n->output_std(), spec.normalization.output_std);
    spec.normalization.residual_base = static_cast<ResidualBase>(n->residual_base());
    spec.normalization.velocity_span = n->velocity_span();
  }
  if (const auto* f = m->input_features()) {
    for (auto x : *f) spec.input_features.push_back(static_cast<InputFeature>(x));
  }
  // An absent input statistic means 0 (mean) or 1 (std) for every input channel (as the runtime
  // reads it), so a box model without them must not come back with the 2-channel defaults:
  // rebuilt, those would be refused (fuzz_model_loader found it).
  const size_t channels = spec.input_features.empty() ? 2 : spec.input_features.size();
  const s::Normalization* norm = m->normalization();
  if (norm == nullptr || norm->input_mean() == nullptr) spec.normalization.input_mean.assign(channels, 0.0f);
  if (norm == nullptr || norm->input_std() == nullptr) spec.normalization.input_std.assign(channels, 1.0f);
  spec.provenance = ProvenanceOf(m);
  return spec;
}

std::vector<LayerSpec> CnnLayerShapes(const std::vector<uint32_t>& filters, uint32_t kernel,
                                      const std::vector<uint32_t>& dense, uint32_t output_steps,
                                      Activation activation, uint32_t input_channels, LayerKind pool,
                                      uint32_t input_steps) {
  std::vector<LayerSpec> layers;
  uint32_t channels = input_channels;
  for (uint32_t f : filters) {
    LayerSpec l;
    l.kind = LayerKind::kConv1D;
    l.in = channels;
    l.out = f;
    l.kernel_size = kernel;
    l.activation = activation;
    layers.push_back(l);
    channels = f;
  }
  LayerSpec pooling;
  pooling.kind = pool;
  layers.push_back(pooling);
  if (pool == LayerKind::kFlatten) channels *= input_steps;
  for (uint32_t d : dense) {
    LayerSpec l;
    l.kind = LayerKind::kDense;
    l.in = channels;
    l.out = d;
    l.activation = activation;
    layers.push_back(l);
    channels = d;
  }
  LayerSpec head;
  head.kind = LayerKind::kDense;
  head.in = channels;
  head.out = 2 * output_steps;
  layers.push_back(head);
  return layers;
}

}  // namespace trajcast::formats
