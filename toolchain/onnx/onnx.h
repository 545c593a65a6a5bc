// ONNX in and out (docs/ONNX.md is the contract: tensor layout, metadata keys, ops and opsets).
//
//   ReadOnnx:   ONNX bytes (+ optional --meta JSON) -> the model in layer form (formats::ModelSpec),
//               checked against what the runtime runs; every refusal throws std::runtime_error
//               "<name>: <problem>" naming the node, op type and opset or the metadata key.
//   EvaluateOnnx: the same bytes evaluated node by node in double precision (plain loops on ONNX
//               semantics, independent of the mapping to layers and of the runtime): the reference
//               the importer and the tests check the runtime's forecasts against.
//   WriteOnnx:  a model in layer form -> ONNX bytes (opset 13) with the metadata keys.
//
// Graph form: one input [batch, C, alpha] float (channels x, y[, w, h], normalised as the model's
// Normalization says), one output per network [batch, 2 * steps] in horizon order (x0, y0, x1,
// y1, ...), networks in file order (an ensemble: member after member). Toolchain only: the runtime
// never links protobuf.
#ifndef TRAJCAST_TOOLCHAIN_ONNX_ONNX_H_
#define TRAJCAST_TOOLCHAIN_ONNX_ONNX_H_

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "formats/model_file.h"
#include "trajcast/forecaster.h"

namespace trajcast::onnx_io {

inline constexpr int kMinOpset = 11, kMaxOpset = 17;  // default-domain opsets read
inline constexpr int kWriteOpset = 13;                // what WriteOnnx emits

struct OnnxModel {
  formats::ModelSpec spec;   // layer form: Conv1D / GlobalMaxPool1D / Flatten / Dense, plain layouts, fp32
  int64_t opset = 0;         // of the default domain
  std::string producer;      // producer_name producer_version
  uint32_t input_channels = 2;
  std::string name, sha256;  // the name given to ReadOnnx, the SHA-256 of the bytes (provenance)
};

// Parses and maps the graph; the metadata comes from metadata_props and `meta` (a JSON object of
// the same keys, may be null); a key in both must agree. `name` prefixes every error message.
OnnxModel ReadOnnx(const std::vector<uint8_t>& bytes, const std::string& name, const nlohmann::json* meta = nullptr);

// The graph's outputs for `input` [batch][C][T] (row-major), one vector per graph output, each
// [batch][2 * steps]. Throws like ReadOnnx on graphs it cannot evaluate.
std::vector<std::vector<double>> EvaluateOnnx(const std::vector<uint8_t>& bytes, const std::vector<double>& input,
                                              size_t batch, size_t channels, size_t steps);

// A layer-form spec (Conv1D plain or Blocked16, fp32; GlobalMaxPool1D or Flatten; Dense fp32) as
// an ONNX model with every metadata key (docs/ONNX.md). Throws on a folded or reduced-precision spec.
std::vector<uint8_t> WriteOnnx(const formats::ModelSpec& spec, const std::string& graph_name = "trajcast");

// Past windows for the checks: `count` tracks [count][alpha] of (x, y[, w, h]) pixels, random walks
// in a 1242 x 375 image with box sizes, deterministic in `seed`.
struct Windows {
  size_t count = 0, alpha = 0, channels = 2;
  std::vector<float> px;  // [count][alpha][channels]
};
Windows MakeWindows(size_t count, uint32_t alpha, uint32_t channels, uint32_t seed);

// The forecasts [count][2 * horizon] px the ONNX graph gives for the windows, computed in double:
// the schema's normalisation, residual base, strategy (iterative roll-out) and ensemble mean
// around EvaluateOnnx. `model` is ReadOnnx's result for the same bytes.
std::vector<double> ReferenceForecasts(const std::vector<uint8_t>& bytes, const OnnxModel& model, const Windows& w);

// The runtime's forecasts [count][2 * horizon] for a model file (Init with the kernel path given).
// Throws with the runtime's status name when it refuses the file.
std::vector<float> RuntimeForecasts(const std::vector<uint8_t>& model_file, const Windows& w,
                                    KernelPath path = KernelPath::kAuto);

// Worst error of `got` against `want` (both [count][2 * horizon] px), per window relative to the
// largest |want - last observed position| of that window (the part the network moves).
struct Comparison {
  double max_abs_px = 0, max_relative = 0;
};
Comparison Compare(const std::vector<float>& got, const std::vector<double>& want, const Windows& w);

// The model file of an imported model: provenance completed, folded as `trajcast export` folds
// (fp32 kernels) when `fold` and every network is linear, Conv1D layers blocked as export stores
// them; appends a line per step to `notes`. Throws naming the runtime's status when it refuses it.
std::vector<uint8_t> BuildModel(const OnnxModel& model, bool fold, std::vector<std::string>* notes);

// `trajcast export --format onnx`: a model file in layer form (fp32) -> WriteOnnx bytes, imported
// back (BuildModel) and compared with the original through the runtime on every kernel path;
// written to `out` atomically only when the worst relative error is within `tolerance`.
std::vector<std::string> ExportOnnx(const std::vector<uint8_t>& model_file, const std::string& out, double tolerance);

// `trajcast import onnx`: read, fold as `export` does (unless no_fold), build the model file,
// verify it with the runtime and compare it with the double-precision graph on `windows` windows
// on every kernel path of this host; throws (nothing written) when the worst relative error exceeds
// `tolerance`, else writes `out` atomically. Returns lines to print.
struct ImportOptions {
  std::string model, out, meta;  // meta: path of a JSON file, may be empty
  bool no_fold = false;
  double tolerance = 1e-4;
  size_t windows = 16;
};
std::vector<std::string> ImportOnnxFile(const ImportOptions& options);

}  // namespace trajcast::onnx_io

#endif  // TRAJCAST_TOOLCHAIN_ONNX_ONNX_H_
