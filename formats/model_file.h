// Host-side view of the model file (schemas/trajcast_model.fbs): build one from plain structs, or
// read one back for `trajcast inspect`. The runtime has its own zero-copy reader; this one copies.
#ifndef TRAJCAST_FORMATS_MODEL_FILE_H_
#define TRAJCAST_FORMATS_MODEL_FILE_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "trajcast/forecaster.h"

namespace trajcast::formats {

enum class LayerKind { kConv1D, kDense, kGlobalMaxPool1D, kFoldedConvPool, kFlatten };  // kFlatten: 1.6

// The schema (schemas/trajcast_model.fbs) is the one source of these values: Activation mirrors
// schema::Activation and trajcast::Strategy (runtime/include/trajcast/forecaster.h) mirrors
// schema::Strategy (likewise trajcast::WeightType, and ResidualBase here), each checked by static_asserts where the
// schema is compiled in (model_file.cc here, model_check.cc in the runtime). Every other layer uses these enums and
// the names below; none declares its own.
enum class Activation : uint8_t { kLinear = 0, kRelu = 1 };
using WeightType = ::trajcast::WeightType;  // the runtime's (ModelInfo::weights); kInt8: schema 1.4
// schema 1.2; kTapPairs4 (1.6): FoldedConvPool Int8 in the Cortex-M7 kernel's order (FoldedWeightIndex)
enum class WeightLayout : uint8_t { kPlain = 0, kBlocked16 = 1, kTapPairs4 = 2 };
enum class ResidualBase : uint8_t { kNone = 0, kConstantVelocity = 1 };
enum class InputFeature : uint8_t { kX = 0, kY = 1, kBoxWidth = 2, kBoxHeight = 3 };  // schema 1.3

const char* ActivationName(Activation a);  // "linear", "relu"
const char* StrategyName(Strategy s);      // "joint", "independent", "iterative"
// Throw std::runtime_error "unknown activation 'x' (linear, relu)" (and likewise for strategies).
Activation ParseActivation(const std::string& name);
Strategy ParseStrategy(const std::string& name);

struct LayerSpec {
  LayerKind kind = LayerKind::kDense;
  uint32_t in = 0;           // Conv1D: in_channels; Dense: in_features
  uint32_t out = 0;          // Conv1D: out_channels; Dense: out_features
  uint32_t kernel_size = 0;  // Conv1D only
  Activation activation = Activation::kLinear;
  std::vector<float> weights;  // Conv1D [out][kernel][in]; Dense [out][in];
                               // FoldedConvPool (Float32) [num_kernels][window][in][out]
  std::vector<float> bias;     // [out]; FoldedConvPool [num_kernels][out]
  // FoldedConvPool and Dense (schema 1.5 Float16, 1.6 Int8): how the weights are stored.
  WeightType weight_type = WeightType::kFloat32;
  std::vector<uint16_t> weights_f16;     // Float16: same layout as weights, binary16 bits
  // FoldedConvPool only (schema 1.1; see schemas/trajcast_model.fbs):
  uint32_t steps = 0, window = 0, window_left = 0;
  std::vector<uint32_t> kernel_of_step;  // [steps]
  std::vector<int8_t> weights_i8;        // Int8 (1.4): same layout, q in [-127, 127]; weight = q * scale
  std::vector<float> weight_scales;      // Int8 (1.4): [num_kernels][out], the scale of each (k, c)
                                         // (Dense Int8, 1.6: weights_i8 [out][in], weight_scales [out])
  // Schema 1.2 (Conv1D and FoldedConvPool): the order of weights / weights_f16 / weights_i8. Blocked16 is
  // Conv1D [out / 16][kernel][in][16], FoldedConvPool [out / 16][num_kernels][window][in][16]
  // (out % 16 == 0), see ConvWeightIndex and FoldedWeightIndex.
  WeightLayout weight_layout = WeightLayout::kPlain;
  // FoldedConvPool, schema 1.7 (both empty: untrimmed): kernel k stores only the taps from
  // kernel_first_tap[k] on, as rows [kernel_first_row[k], kernel_first_row[k + 1]) (a row = one tap
  // and input channel). See FoldedWeightIndex below and TrimFoldedKernels (toolchain/export/fold.h).
  std::vector<uint32_t> kernel_first_tap;  // [num_kernels]
  std::vector<uint32_t> kernel_first_row;  // [num_kernels + 1]
};

// Index in a Conv1D's weights of output channel o, tap k, input channel i, in either layout.
inline size_t ConvWeightIndex(WeightLayout layout, size_t kernel, size_t in, size_t o, size_t k, size_t i) {
  if (layout == WeightLayout::kPlain) return (o * kernel + k) * in + i;
  return (((o / 16) * kernel + k) * in + i) * 16 + o % 16;
}

// Index in a FoldedConvPool's weights of kernel k, tap d, input channel i, output channel c, in
// either layout (num_kernels = bias.size() / out).
inline size_t FoldedWeightIndex(WeightLayout layout, size_t num_kernels, size_t window, size_t in, size_t out,
                                size_t k, size_t d, size_t i, size_t c) {
  const size_t row = (k * window + d) * in + i;
  if (layout == WeightLayout::kPlain) return row * out + c;
  if (layout == WeightLayout::kTapPairs4) {  // out % 4 == 0, in even: rows of kernel k in pairs
    const size_t r = d * in + i, pairs = window * in / 2;
    return (((c / 4) * num_kernels + k) * pairs + r / 2) * 8 + ((c % 4) / 2) * 4 + (r % 2) * 2 + c % 2;
  }
  return ((c / 16) * num_kernels * window * in + row) * 16 + c % 16;
}

// The same for a FoldedConvPool layer as stored, trimmed (schema 1.7) or not: tap d must be one the
// kernel stores (FoldedStoresTap).
inline size_t FoldedWeightIndex(const LayerSpec& l, size_t k, size_t d, size_t i, size_t c) {
  const size_t num_kernels = l.bias.size() / l.out;
  if (l.kernel_first_row.empty()) return FoldedWeightIndex(l.weight_layout, num_kernels, l.window, l.in, l.out, k, d, i, c);
  const size_t rows = l.kernel_first_row.back(), row = l.kernel_first_row[k] + (d - l.kernel_first_tap[k]) * l.in + i;
  if (l.weight_layout == WeightLayout::kPlain) return row * l.out + c;
  if (l.weight_layout == WeightLayout::kTapPairs4) {
    return ((c / 4) * (rows / 2) + row / 2) * 8 + ((c % 4) / 2) * 4 + (row % 2) * 2 + c % 2;
  }
  return ((c / 16) * rows + row) * 16 + c % 16;
}

// Whether kernel k of a FoldedConvPool layer stores tap d (always, untrimmed).
inline bool FoldedStoresTap(const LayerSpec& l, size_t k, size_t d) {
  if (l.kernel_first_row.empty()) return d < l.window;
  const size_t taps = (l.kernel_first_row[k + 1] - l.kernel_first_row[k]) / l.in;
  return d >= l.kernel_first_tap[k] && d < l.kernel_first_tap[k] + taps;
}

struct NetworkSpec {
  uint32_t first_step = 0;
  uint32_t output_steps = 0;
  std::vector<LayerSpec> layers;
};

struct NormalizationSpec {
  bool relative_to_last = false;
  // One entry per input feature (ModelSpec::input_features): 2 for (x, y), 4 with the box (w, h).
  std::vector<float> input_mean{0, 0}, input_std{1, 1};
  std::array<float, 2> output_mean{0, 0}, output_std{1, 1};
  // Schema 1.1: the output is a residual on the constant-velocity extrapolation (formula in the
  // schema); velocity_span in [1, alpha - 1].
  ResidualBase residual_base = ResidualBase::kNone;
  uint32_t velocity_span = 1;
};

struct ProvenanceSpec {
  std::string tool_version, created_utc, training_data_sha256, method, settings_json;
  std::vector<std::pair<std::string, double>> metrics;
};

struct ModelSpec {
  uint16_t schema_major = kSchemaMajor;
  uint16_t schema_minor = kSchemaMinor;
  uint32_t alpha = 25;
  uint32_t beta = 50;
  Strategy strategy = Strategy::kJoint;
  std::vector<NetworkSpec> networks;
  NormalizationSpec normalization;
  ProvenanceSpec provenance;
  uint64_t scratch_arena_bytes = 0;  // filled by BuildModelFile (or forced, see below)
  // Schema 1.3: the network input channels; empty = absent = [X, Y]. Box inputs:
  // BoxInputFeatures(), with normalization.input_mean / input_std of 4 entries.
  std::vector<InputFeature> input_features;
  // Schema 1.6: members of an ensemble; `networks` holds them one after another (see the schema).
  uint32_t ensemble_size = 1;
  // Schema 1.6: vehicles per network call for a model with Conv1D layers (0 or 1: one; the
  // runtime's scratch grows with it; see the schema).
  uint32_t layer_batch = 0;
};

inline std::vector<InputFeature> BoxInputFeatures() {
  return {InputFeature::kX, InputFeature::kY, InputFeature::kBoxWidth, InputFeature::kBoxHeight};
}

// Serialises the spec. Unless force_scratch_bytes is given, the runtime's own planner computes
// scratch_arena_bytes, and a spec the runtime rejects throws std::runtime_error with the status
// name. Tests that need deliberately invalid files pass force_scratch_bytes.
std::vector<uint8_t> BuildModelFile(const ModelSpec& spec,
                                    std::optional<uint64_t> force_scratch_bytes = std::nullopt);

// Reads a file back (FlatBuffers verifier only; semantic checks are the runtime's). Throws
// std::runtime_error when the bytes are not a structurally valid model file.
ModelSpec ParseModelFile(const std::vector<uint8_t>& bytes);

// The provenance alone (the same reader ParseModelFile uses), for tools that learn everything else
// from the runtime (Forecaster::Verify). Throws like ParseModelFile.
ProvenanceSpec ReadProvenance(const uint8_t* bytes, size_t size);

// Convenience for tests and the exporter: the layer list of the paper's CNN and friends.
// conv filters with the given kernel and activation, the pool (kGlobalMaxPool1D, or kFlatten over
// input_steps, schema 1.6; filters may be empty only with kFlatten), dense hidden sizes, then a
// linear head of 2 * output_steps. Weights are zero-sized: the caller fills them.
std::vector<LayerSpec> CnnLayerShapes(const std::vector<uint32_t>& filters, uint32_t kernel,
                                      const std::vector<uint32_t>& dense, uint32_t output_steps,
                                      Activation activation, uint32_t input_channels = 2,
                                      LayerKind pool = LayerKind::kGlobalMaxPool1D, uint32_t input_steps = 0);

}  // namespace trajcast::formats

#endif  // TRAJCAST_FORMATS_MODEL_FILE_H_
