// Checkpoint -> model file (.tcm), the runtime round trip, and `inspect`.
#ifndef TRAJCAST_TOOLCHAIN_EXPORT_EXPORT_H_
#define TRAJCAST_TOOLCHAIN_EXPORT_EXPORT_H_

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "formats/model_file.h"
#include "toolchain/train/cnn_model.h"

namespace trajcast::exporter {

struct RoundTrip {
  size_t windows = 0;
  double max_abs_error = 0;  // px, runtime forecast vs Eigen forward, over every step and coordinate
  size_t arena_bytes = 0;    // RequiredArenaBytes for one vehicle
};

// Loads `model` with trajcast::Forecaster (one vehicle), feeds each row of past [n][2*alpha] as
// alpha observations (with box inputs through ObserveBox, the sizes from box [n][2*alpha]) and
// compares its forecast with forecaster.Predict. Throws std::runtime_error with the runtime's
// status name when the runtime rejects the file or a call.
RoundTrip CheckWithRuntime(const std::vector<uint8_t>& model, const train::CnnForecaster& forecaster,
                           const train::Matrix& past, const train::Matrix& box = train::Matrix());

// CheckWithRuntime against given expected forecasts ([n][2*horizon] px): an ensemble's round trip
// compares with the mean of its members' toolchain forecasts.
RoundTrip CompareWithRuntime(const std::vector<uint8_t>& model, const train::Matrix& expected, uint32_t alpha,
                             uint32_t horizon, bool box_inputs, const train::Matrix& past,
                             const train::Matrix& box = train::Matrix());

struct ExportResult {
  std::vector<uint8_t> bytes;
  RoundTrip round_trip;
  uint32_t members = 1;          // ensemble members exported (the file's ensemble_size, before a collapse)
  bool collapsed = false;        // an all-linear ensemble written as one network set (fold.h)
  bool flatten_folded = false;   // a linear Conv1D* -> Flatten -> Dense* stack stored as one matrix
  bool folded = false;           // written in the folded form (or a linear Flatten stack as one matrix)
  formats::WeightType weights = formats::WeightType::kFloat32;  // of the folded kernels written
  std::vector<std::string> notes;  // one line each, for the CLI to print
};

// Builds the model file from a checkpoint (best networks, normalisation, strategy, provenance
// (test metrics: a single member's only; an ensemble's are in the run's report.json)
// from its header: data hash, settings, test metrics), checks it against the runtime on the test
// windows stored in the checkpoint, and writes it atomically only when the maximum error is within
// `tolerance` px (else throws, and nothing is written).
ExportResult ExportCheckpoint(const std::string& checkpoint, const std::string& out, double tolerance = 1e-3);

// The network form written: by default the exact fold (toolchain/export/fold.h)
// when every network allows it (all-linear conv stacks); fold = false keeps the layers. weights
// = kFloat16 stores the folded kernels in binary16 (needs a foldable model).
struct ExportForm {
  bool fold = true;
  formats::WeightType weights = formats::WeightType::kFloat32;
  // Weight order of the folded kernels and of the Conv1D layers kept: Blocked16 when the width
  // allows (what the SIMD kernels stream), or Plain (what a runtime of schema 1.1 reads).
  formats::WeightLayout layout = formats::WeightLayout::kBlocked16;
  // A run trained with --ensemble K has <stem>.member1..K.ckpt beside <stem>.ckpt (the best
  // member's copy): by default all K are written as one ensemble model (schema 1.6, method
  // cnn_<s>, round trip against the mean of the members' forecasts); best_member writes the
  // checkpoint given alone (method cnn_<s>_best_member).
  bool best_member = false;
  // Schema 1.6: vehicles per network call of ForecastAll for a model that keeps Conv1D layers
  // (ReLU, --no-fold); 1 = one. The runtime's scratch grows with it (Model.layer_batch).
  uint32_t layer_batch = 1;
  // With weights = kFloat32: write fp16 weights instead when the model folds and the fp16 file's
  // round trip is within fp16_tolerance px (the file is then held to that limit); otherwise fp32,
  // held to the tolerance given, with a note saying why (the layer form is fp32 only; or the fp16
  // error). `trajcast export` sets it
  // unless --weights is given: fp16 is its default where it holds. Half the weight bytes per
  // forecast: the folded paper model reads about 1 MB instead of 2 (docs/RESULTS.md).
  bool fp16_when_within = false;
  double fp16_tolerance = 0.25;  // px: 0.14 px on a KITTI model, ADE unchanged
};
ExportResult ExportCheckpoint(const std::string& checkpoint, const std::string& out, double tolerance,
                              const ExportForm& form);
// The same checks without writing (`out` names the file in messages): `export --format onnx`
// writes r.bytes, the layer form, as ONNX instead (toolchain/onnx).
ExportResult ExportCheckpointChecked(const std::string& checkpoint, const std::string& out, double tolerance,
                                     const ExportForm& form);

// `trajcast inspect`: prints what the file holds, then verifies it with the runtime (Init with
// one vehicle). Returns false (after printing why) when the runtime rejects it; throws when the
// bytes are not a structurally valid model file.
bool InspectModel(const std::vector<uint8_t>& bytes, std::ostream& out);

}  // namespace trajcast::exporter

#endif  // TRAJCAST_TOOLCHAIN_EXPORT_EXPORT_H_
