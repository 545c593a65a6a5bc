#include "toolchain/export/export.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <memory>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "formats/atomic_file.h"
#include "formats/model_file.h"
#include "toolchain/export/fold.h"
#include "toolchain/train/run.h"
#include "host/version.h"
#include "trajcast/forecaster.h"
#include "trajcast/status.h"

namespace trajcast::exporter {
namespace {

using train::CnnCheckpoint;
using train::CnnForecaster;
using train::LoadCheckpoint;
using train::Matrix;
using train::UtcNow;

using Json = nlohmann::json;

// 16-byte aligned heap copy (model bytes and arena must be aligned for the runtime).
class AlignedBuffer {
 public:
  explicit AlignedBuffer(size_t bytes) : raw_(new uint8_t[bytes + kArenaAlignment]), size_(bytes) {
    const auto p = reinterpret_cast<uintptr_t>(raw_.get());
    data_ = raw_.get() + (kArenaAlignment - p % kArenaAlignment) % kArenaAlignment;
  }
  uint8_t* data() { return data_; }
  size_t size() const { return size_; }

 private:
  std::unique_ptr<uint8_t[]> raw_;
  uint8_t* data_;
  size_t size_;
};

void Check(Status s, const char* what) {
  if (s != Status::kOk) throw std::runtime_error(std::string("runtime ") + what + ": " + StatusName(s));
}

}  // namespace

RoundTrip CheckWithRuntime(const std::vector<uint8_t>& model, const CnnForecaster& forecaster, const Matrix& past,
                           const Matrix& box) {
  AlignedBuffer m(model.size());
  std::memcpy(m.data(), model.data(), model.size());
  size_t arena_bytes = 0;
  Check(Forecaster::RequiredArenaBytes(m.data(), m.size(), 1, &arena_bytes), "RequiredArenaBytes");
  AlignedBuffer arena(arena_bytes);
  Forecaster fc;
  Check(fc.Init(m.data(), m.size(), arena.data(), arena.size(), 1), "Init");
  const uint32_t alpha = forecaster.alpha, horizon = forecaster.horizon();
  if (fc.info().alpha != alpha || fc.info().horizon != horizon) {
    throw std::runtime_error("runtime reads alpha/horizon " + std::to_string(fc.info().alpha) + "/" +
                             std::to_string(fc.info().horizon) + ", the checkpoint has " + std::to_string(alpha) +
                             "/" + std::to_string(horizon));
  }
  const bool with_box = forecaster.box_inputs();
  if (fc.info().input_channels != (with_box ? 4u : 2u)) {
    throw std::runtime_error("runtime reads " + std::to_string(fc.info().input_channels) +
                             " input channels, the checkpoint has " + (with_box ? "4" : "2"));
  }
  if (with_box && (box.rows() != past.rows() || box.cols() != past.cols())) {
    throw std::runtime_error("the round trip of a box-input model needs the test windows' box sizes");
  }
  const Matrix expected = forecaster.Predict(past, box);
  RoundTrip rt;
  rt.arena_bytes = arena_bytes;
  std::vector<float> out(2 * static_cast<size_t>(horizon));
  for (Eigen::Index r = 0; r < past.rows(); ++r) {
    const uint32_t id = 7;
    for (uint32_t t = 0; t < alpha; ++t) {
      if (with_box) {
        Check(fc.ObserveBox(id, t, past(r, 2 * t), past(r, 2 * t + 1), box(r, 2 * t), box(r, 2 * t + 1)), "ObserveBox");
      } else {
        Check(fc.Observe(id, t, past(r, 2 * t), past(r, 2 * t + 1)), "Observe");
      }
    }
    Check(fc.Forecast(id, out.data(), out.size()), "Forecast");
    for (size_t k = 0; k < out.size(); ++k) {
      const double e = std::fabs(static_cast<double>(out[k]) - expected(r, static_cast<Eigen::Index>(k)));
      if (!(e <= rt.max_abs_error)) rt.max_abs_error = std::isnan(e) ? INFINITY : e;
    }
    Check(fc.Remove(id), "Remove");
    ++rt.windows;
  }
  return rt;
}

ExportResult ExportCheckpoint(const std::string& checkpoint, const std::string& out, double tolerance) {
  return ExportCheckpoint(checkpoint, out, tolerance, ExportForm{});
}

ExportResult ExportCheckpoint(const std::string& checkpoint, const std::string& out, double tolerance,
                              const ExportForm& form) {
  const CnnCheckpoint ck = LoadCheckpoint(checkpoint);
  formats::ModelSpec spec = ck.best.ToModelSpec();
  const Json& h = ck.header;
  spec.provenance.tool_version = kToolVersion;
  spec.provenance.created_utc = UtcNow();
  spec.provenance.training_data_sha256 = h.value("tracks_sha256", std::string());
  spec.provenance.method = std::string("cnn_") + formats::StrategyName(ck.best.strategy);
  spec.provenance.settings_json = h.value("settings", Json::object()).dump();
  if (h.contains("test_metrics")) {
    const Json& m = h.at("test_metrics");
    for (const char* k : {"mse", "ade", "fde", "median_displacement", "p90_displacement"}) {
      if (m.contains(k)) spec.provenance.metrics.emplace_back(std::string("test_") + k, m.at(k).get<double>());
    }
    if (m.contains("windows")) spec.provenance.metrics.emplace_back("test_windows", m.at("windows").get<double>());
    std::sort(spec.provenance.metrics.begin(), spec.provenance.metrics.end());
  }
  if (form.fold && exporter::CanFold(spec)) {
    exporter::FoldOptions fo;
    fo.weights = form.weights;
    fo.layout = form.layout;
    spec = exporter::FoldModel(spec, fo);
  } else if (form.weights != formats::WeightType::kFloat32) {
    throw std::runtime_error(checkpoint + ": reduced-precision weights need the folded form (a linear model, no --no-fold)");
  }
  exporter::PackConvLayers(&spec, form.layout);  // the layers that stay (ReLU models, --no-fold)
  ExportResult r;
  r.bytes = formats::BuildModelFile(spec);
  if (!h.contains("test_past")) throw std::runtime_error(checkpoint + ": holds no test windows to check the export on");
  const Json& tp = h.at("test_past");
  const std::vector<float> data = tp.at("data");
  const Eigen::Index rows = tp.at("rows"), cols = tp.at("cols");
  if (static_cast<Eigen::Index>(data.size()) != rows * cols || cols != 2 * static_cast<Eigen::Index>(ck.best.alpha)) {
    throw std::runtime_error(checkpoint + ": test windows have the wrong shape");
  }
  const Matrix past = Eigen::Map<const Matrix>(data.data(), rows, cols);
  Matrix box;
  if (ck.best.box_inputs()) {  // the test windows' box sizes, stored beside them by train
    if (!h.contains("test_box")) throw std::runtime_error(checkpoint + ": holds no test box sizes to check the export on");
    const std::vector<float> bd = h.at("test_box").at("data");
    if (static_cast<Eigen::Index>(bd.size()) != rows * cols) throw std::runtime_error(checkpoint + ": test box sizes have the wrong shape");
    box = Eigen::Map<const Matrix>(bd.data(), rows, cols);
  }
  r.round_trip = CheckWithRuntime(r.bytes, ck.best, past, box);
  if (!(r.round_trip.max_abs_error <= tolerance)) {
    std::ostringstream msg;
    msg << "export round trip failed: runtime and Eigen forecasts differ by up to " << r.round_trip.max_abs_error
        << " px on " << r.round_trip.windows << " test windows (limit " << tolerance << " px); " << out
        << " not written";
    throw std::runtime_error(msg.str());
  }
  formats::WriteFileAtomically(out, r.bytes);
  return r;
}

namespace {

// Schema version, strategy, inputs, normalisation, form and residual base.
void InspectHeader(const formats::ModelSpec& spec, size_t bytes, std::ostream& out) {
  out << "schema " << spec.schema_major << "." << spec.schema_minor << ", " << bytes << " bytes\n";
  out << "strategy " << formats::StrategyName(spec.strategy) << ", alpha " << spec.alpha << ", beta " << spec.beta
      << " (horizon " << (spec.beta - spec.alpha) << ")\n";
  const auto& n = spec.normalization;
  auto list = [](const std::vector<float>& v) {
    std::ostringstream o;
    o << "(";
    for (size_t i = 0; i < v.size(); ++i) o << (i ? ", " : "") << v[i];
    return o.str() + ")";
  };
  out << "inputs: ";
  if (spec.input_features.empty()) {
    out << "x, y (schema 1.2 form: no input_features)";
  } else {
    const char* names[] = {"x", "y", "box width", "box height"};
    for (size_t i = 0; i < spec.input_features.size(); ++i) {
      const auto f = static_cast<size_t>(spec.input_features[i]);
      out << (i ? ", " : "") << (f < 4 ? names[f] : "unknown");
    }
  }
  out << "\n";
  out << "normalisation: " << (n.relative_to_last ? "relative to the last position" : "absolute pixels")
      << ", input mean " << list(n.input_mean) << " std " << list(n.input_std) << ", output mean ("
      << n.output_mean[0] << ", " << n.output_mean[1] << ") std (" << n.output_std[0] << ", " << n.output_std[1]
      << ")\n";
  bool folded = !spec.networks.empty();
  for (const auto& net : spec.networks) {
    folded = folded && !net.layers.empty() && net.layers[0].kind == formats::LayerKind::kFoldedConvPool;
  }
  out << "form: " << (folded ? "folded (exact fold of the linear conv stack and dense chain, schema 1.1)"
                             : "layers (layer by layer)")
      << "\n";
  if (n.residual_base == formats::ResidualBase::kConstantVelocity) {
    out << "residual base: constant velocity over the last " << n.velocity_span << " step(s)\n";
  }
}

// One line per layer.
void InspectLayer(const formats::LayerSpec& l, std::ostream& out) {
  out << "  ";
  switch (l.kind) {
    case formats::LayerKind::kConv1D:
      out << "Conv1D " << l.in << " -> " << l.out << ", kernel " << l.kernel_size
          << (l.weight_layout == formats::WeightLayout::kBlocked16 ? ", blocked by 16 channels" : "");
      break;
    case formats::LayerKind::kDense:
      out << "Dense " << l.in << " -> " << l.out
          << (l.weight_type == formats::WeightType::kFloat16 ? ", fp16 weights" : "");
      break;
    case formats::LayerKind::kGlobalMaxPool1D:
      out << "GlobalMaxPool1D";
      break;
    case formats::LayerKind::kFlatten:
      out << "Flatten";
      break;
    case formats::LayerKind::kFoldedConvPool:
      out << "FoldedConvPool " << l.in << " -> " << l.out << ", " << l.steps << " positions, window " << l.window
          << " (" << l.window_left << " left), " << (l.out ? l.bias.size() / l.out : 0) << " distinct kernels, "
          << (l.weight_type == formats::WeightType::kFloat16 ? "fp16 weights, "
              : l.weight_type == formats::WeightType::kInt8  ? "int8 weights (one scale per kernel and channel), "
                                                             : "fp32 weights, ")
          << (l.weight_layout == formats::WeightLayout::kBlocked16 ? "blocked by 16 channels" : "plain layout");
      break;
  }
  if (l.kind != formats::LayerKind::kGlobalMaxPool1D && l.kind != formats::LayerKind::kFoldedConvPool &&
      l.kind != formats::LayerKind::kFlatten) {
    out << ", " << formats::ActivationName(l.activation);
  }
  out << "\n";
}

// The runtime's verdict on the file: Init with one vehicle.
bool VerifyWithRuntime(const std::vector<uint8_t>& bytes, std::ostream& out) {
  AlignedBuffer m(bytes.size());
  std::memcpy(m.data(), bytes.data(), bytes.size());
  size_t arena = 0;
  Status s = Forecaster::RequiredArenaBytes(m.data(), m.size(), 1, &arena);
  if (s != Status::kOk) {
    out << "verify: REJECTED by the runtime: " << StatusName(s) << "\n";
    return false;
  }
  AlignedBuffer a(arena);
  Forecaster fc;
  s = fc.Init(m.data(), m.size(), a.data(), a.size(), 1);
  if (s != Status::kOk) {
    out << "verify: REJECTED by the runtime at Init: " << StatusName(s) << "\n";
    return false;
  }
  out << "verify: OK (runtime Init with 1 vehicle: arena " << arena << " bytes, " << fc.arena_used_bytes()
      << " used)\n";
  out << "runtime: kernel path " << fc.kernel_path_name() << ", " << (fc.info().folded ? "folded" : "layer-by-layer")
      << " network, " << Forecaster::WeightTypeName(fc.info().weights) << " weights, up to "
      << fc.info().batch_capacity << " vehicle(s) per network call\n";
  return true;
}

}  // namespace

bool InspectModel(const std::vector<uint8_t>& bytes, std::ostream& out) {
  const formats::ModelSpec spec = formats::ParseModelFile(bytes);
  InspectHeader(spec, bytes.size(), out);
  size_t total = 0;
  for (size_t i = 0; i < spec.networks.size(); ++i) {
    const auto& net = spec.networks[i];
    size_t params = 0;
    for (const auto& l : net.layers) {
      params += l.weights.size() + l.weights_f16.size() + l.weights_i8.size() + l.weight_scales.size() + l.bias.size();
    }
    total += params;
    out << "network " << i << ": steps [" << net.first_step << ", " << net.first_step + net.output_steps << "), "
        << net.layers.size() << " layers, " << params << " parameters\n";
    for (const auto& l : net.layers) InspectLayer(l, out);
  }
  out << "parameters: " << total << "; scratch arena (stored): " << spec.scratch_arena_bytes << " bytes\n";
  const auto& p = spec.provenance;
  out << "provenance: tool " << p.tool_version << ", created " << p.created_utc << ", method " << p.method
      << "\n  training data sha256 " << p.training_data_sha256 << "\n";
  for (const auto& [k, v] : p.metrics) out << "  " << k << " = " << v << "\n";
  if (!p.settings_json.empty()) out << "  settings " << p.settings_json << "\n";
  return VerifyWithRuntime(bytes, out);
}

}  // namespace trajcast::exporter
