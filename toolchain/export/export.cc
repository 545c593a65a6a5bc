#include "toolchain/export/export.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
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
  const bool with_box = forecaster.box_inputs();
  if (with_box && (box.rows() != past.rows() || box.cols() != past.cols())) {
    throw std::runtime_error("the round trip of a box-input model needs the test windows' box sizes");
  }
  return CompareWithRuntime(model, forecaster.Predict(past, box), forecaster.alpha, forecaster.horizon(), with_box,
                            past, box);
}

RoundTrip CompareWithRuntime(const std::vector<uint8_t>& model, const Matrix& expected, uint32_t alpha,
                             uint32_t horizon, bool with_box, const Matrix& past, const Matrix& box) {
  AlignedBuffer m(model.size());
  std::memcpy(m.data(), model.data(), model.size());
  size_t arena_bytes = 0;
  Check(Forecaster::RequiredArenaBytes(m.data(), m.size(), 1, &arena_bytes), "RequiredArenaBytes");
  AlignedBuffer arena(arena_bytes);
  Forecaster fc;
  Check(fc.Init(m.data(), m.size(), arena.data(), arena.size(), 1), "Init");
  if (fc.info().alpha != alpha || fc.info().horizon != horizon) {
    throw std::runtime_error("runtime reads alpha/horizon " + std::to_string(fc.info().alpha) + "/" +
                             std::to_string(fc.info().horizon) + ", the checkpoint has " + std::to_string(alpha) +
                             "/" + std::to_string(horizon));
  }
  if (fc.info().input_channels != (with_box ? 4u : 2u)) {
    throw std::runtime_error("runtime reads " + std::to_string(fc.info().input_channels) +
                             " input channels, the checkpoint has " + (with_box ? "4" : "2"));
  }
  if (with_box && (box.rows() != past.rows() || box.cols() != past.cols())) {
    throw std::runtime_error("the round trip of a box-input model needs the test windows' box sizes");
  }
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

namespace {

// <stem>.member<k>.ckpt beside <stem>.ckpt, k = 1, 2, ... (what train --ensemble K writes).
std::vector<std::string> MemberCheckpoints(const std::string& checkpoint) {
  const std::string ext = ".ckpt";
  std::string stem = checkpoint;
  if (stem.size() > ext.size() && stem.compare(stem.size() - ext.size(), ext.size(), ext) == 0) {
    stem.resize(stem.size() - ext.size());
  }
  std::vector<std::string> members;
  for (uint32_t k = 1;; ++k) {
    const std::string m = stem + ".member" + std::to_string(k) + ext;
    if (!std::filesystem::exists(m)) break;
    members.push_back(m);
  }
  return members;
}

bool SameNormalization(const formats::NormalizationSpec& a, const formats::NormalizationSpec& b) {
  return a.relative_to_last == b.relative_to_last && a.input_mean == b.input_mean && a.input_std == b.input_std &&
         a.output_mean == b.output_mean && a.output_std == b.output_std && a.residual_base == b.residual_base &&
         a.velocity_span == b.velocity_span;
}

// The members as one ensemble spec (schema 1.6): member k's networks after member k-1's. They
// must agree on everything but the weights (else the file could not share one normalisation).
formats::ModelSpec EnsembleSpec(const std::vector<CnnCheckpoint>& members) {
  const formats::ModelSpec first = members[0].best.ToModelSpec();
  formats::ModelSpec spec = first;
  for (size_t k = 1; k < members.size(); ++k) {
    const formats::ModelSpec m = members[k].best.ToModelSpec();
    bool same = m.alpha == first.alpha && m.beta == first.beta && m.strategy == first.strategy &&
                m.input_features == first.input_features && SameNormalization(m.normalization, first.normalization) &&
                m.networks.size() == first.networks.size();
    for (size_t j = 0; same && j < m.networks.size(); ++j) {
      same = m.networks[j].first_step == first.networks[j].first_step &&
             m.networks[j].output_steps == first.networks[j].output_steps;
    }
    if (!same) {
      throw std::runtime_error("ensemble member " + std::to_string(k + 1) +
                               " differs from member 1 in shape or normalisation; export one with --member best");
    }
    spec.networks.insert(spec.networks.end(), m.networks.begin(), m.networks.end());
  }
  spec.ensemble_size = static_cast<uint32_t>(members.size());
  return spec;
}

void FillProvenance(const Json& h, bool with_metrics, formats::ProvenanceSpec* p) {
  p->tool_version = kToolVersion;
  p->created_utc = UtcNow();
  p->training_data_sha256 = h.value("tracks_sha256", std::string());
  p->settings_json = h.value("settings", Json::object()).dump();
  if (with_metrics && h.contains("test_metrics")) {
    const Json& m = h.at("test_metrics");
    for (const char* k : {"mse", "ade", "fde", "median_displacement", "p90_displacement"}) {
      if (m.contains(k)) p->metrics.emplace_back(std::string("test_") + k, m.at(k).get<double>());
    }
    if (m.contains("windows")) p->metrics.emplace_back("test_windows", m.at("windows").get<double>());
    std::sort(p->metrics.begin(), p->metrics.end());
  }
}

bool HasLinearFlatten(const formats::ModelSpec& spec) {
  for (const auto& n : spec.networks) {
    bool flatten = false;
    for (const auto& l : n.layers) flatten = flatten || l.kind == formats::LayerKind::kFlatten;
    if (flatten && exporter::CanFold(n)) return true;
  }
  return false;
}

}  // namespace

namespace {

std::string FormatPx(double px) {
  std::ostringstream o;
  o << std::setprecision(3) << px;
  return o.str();
}

// long: one pass from checkpoint(s) to a file checked against the runtime (not yet written), each step a few lines
ExportResult BuildChecked(const std::string& checkpoint, const ExportForm& form) {
  const CnnCheckpoint ck = LoadCheckpoint(checkpoint);
  const std::vector<std::string> member_paths = MemberCheckpoints(checkpoint);
  const bool ensemble = !form.best_member && member_paths.size() > 1;
  std::vector<CnnCheckpoint> members;
  for (size_t k = 0; ensemble && k < member_paths.size(); ++k) members.push_back(LoadCheckpoint(member_paths[k]));
  formats::ModelSpec spec = ensemble ? EnsembleSpec(members) : ck.best.ToModelSpec();
  const std::string method = std::string("cnn_") + formats::StrategyName(ck.best.strategy);
  FillProvenance(ck.header, !ensemble, &spec.provenance);
  spec.provenance.method = member_paths.empty() || ensemble ? method : method + "_best_member";
  ExportResult r;
  r.members = spec.ensemble_size;
  if (form.fold && exporter::CanFold(spec)) {
    exporter::FoldOptions fo;
    fo.weights = form.weights;
    fo.layout = form.layout;
    r.flatten_folded = HasLinearFlatten(spec);
    spec = exporter::FoldModel(spec, fo);
    r.collapsed = spec.ensemble_size < r.members;
    r.folded = true;
    r.weights = form.weights;
  } else if (form.weights != formats::WeightType::kFloat32) {
    throw std::runtime_error(checkpoint + ": reduced-precision weights need the folded form (a linear model, no --no-fold)");
  }
  if (r.flatten_folded) {
    const uint32_t channels = spec.input_features.size() == 4 ? 4 : 2;
    r.notes.push_back("linear stack folded to one matrix per network: Flatten -> Dense " +
                      std::to_string(spec.alpha * channels) + " -> 2 x steps, computed in double and rounded once");
  }
  if (r.collapsed) {
    r.notes.push_back("ensemble of " + std::to_string(r.members) +
                      " linear members collapsed to one network (the exact mean of their matrices; ensemble_size 1)");
  } else if (r.members > 1) {
    r.notes.push_back("ensemble of " + std::to_string(r.members) +
                      " members (schema 1.6): the runtime forecasts their mean; method " + spec.provenance.method);
  }
  exporter::PackConvLayers(&spec, form.layout);  // the layers that stay (ReLU models, --no-fold)
  bool has_conv = false;
  for (const auto& n : spec.networks)
    for (const auto& l : n.layers) has_conv = has_conv || l.kind == formats::LayerKind::kConv1D;
  if (form.layer_batch > 1 && has_conv) {
    spec.layer_batch = form.layer_batch;
    r.notes.push_back("layer form batched: up to " + std::to_string(form.layer_batch) +
                      " vehicles per network call of ForecastAll (schema 1.6 layer_batch; the scratch holds that many)");
  }
  r.bytes = formats::BuildModelFile(spec);
  if (!ck.header.contains("test_past")) throw std::runtime_error(checkpoint + ": holds no test windows to check the export on");
  const Json& tp = ck.header.at("test_past");
  const std::vector<float> data = tp.at("data");
  const Eigen::Index rows = tp.at("rows"), cols = tp.at("cols");
  if (static_cast<Eigen::Index>(data.size()) != rows * cols || cols != 2 * static_cast<Eigen::Index>(ck.best.alpha)) {
    throw std::runtime_error(checkpoint + ": test windows have the wrong shape");
  }
  const Matrix past = Eigen::Map<const Matrix>(data.data(), rows, cols);
  Matrix box;
  if (ck.best.box_inputs()) {  // the test windows' box sizes, stored beside them by train
    if (!ck.header.contains("test_box")) throw std::runtime_error(checkpoint + ": holds no test box sizes to check the export on");
    const std::vector<float> bd = ck.header.at("test_box").at("data");
    if (static_cast<Eigen::Index>(bd.size()) != rows * cols) throw std::runtime_error(checkpoint + ": test box sizes have the wrong shape");
    box = Eigen::Map<const Matrix>(bd.data(), rows, cols);
  }
  if (ensemble) {  // against the mean of the members' toolchain forecasts
    Matrix mean = members[0].best.Predict(past, box);
    for (size_t k = 1; k < members.size(); ++k) mean += members[k].best.Predict(past, box);
    mean /= static_cast<float>(members.size());
    r.round_trip = CompareWithRuntime(r.bytes, mean, ck.best.alpha, ck.best.horizon(), ck.best.box_inputs(), past, box);
  } else {
    r.round_trip = CheckWithRuntime(r.bytes, ck.best, past, box);
  }
  return r;
}

}  // namespace

ExportResult ExportCheckpoint(const std::string& checkpoint, const std::string& out, double tolerance,
                              const ExportForm& form) {
  ExportResult r = ExportCheckpointChecked(checkpoint, out, tolerance, form);
  formats::WriteFileAtomically(out, r.bytes);
  return r;
}

ExportResult ExportCheckpointChecked(const std::string& checkpoint, const std::string& out, double tolerance,
                                     const ExportForm& form) {
  ExportResult r = BuildChecked(checkpoint, form);
  if (form.fp16_when_within && form.weights == formats::WeightType::kFloat32) {
    const double limit = form.fp16_tolerance;
    std::ostringstream why;
    if (!r.folded) {
      why << "weights fp32: the layer form (a network that does not fold, e.g. ReLU, or --no-fold) is fp32 only";
    } else {
      ExportForm half = form;
      half.weights = formats::WeightType::kFloat16;
      ExportResult h;
      bool built = true;
      try {
        h = BuildChecked(checkpoint, half);
      } catch (const std::runtime_error& e) {  // an fp16 weight overflows (FoldModel)
        built = false;
        why << "weights fp32: fp16 cannot hold the folded weights (" << e.what() << ")";
      }
      if (built && h.round_trip.max_abs_error <= limit) {
        h.notes.push_back("weights fp16 (the default where it holds): round trip " +
                          FormatPx(h.round_trip.max_abs_error) + " px within " + FormatPx(limit) +
                          " px; --weights fp32 keeps fp32");
        r = std::move(h);
      } else if (built) {
        why << "weights fp32: the fp16 round trip was " << FormatPx(h.round_trip.max_abs_error) << " px, above "
            << FormatPx(limit) << " px";
      }
    }
    if (!why.str().empty()) r.notes.push_back(why.str());
    if (r.weights == formats::WeightType::kFloat16) tolerance = limit;
  }
  if (!(r.round_trip.max_abs_error <= tolerance)) {
    std::ostringstream msg;
    msg << "export round trip failed: runtime and Eigen forecasts differ by up to " << r.round_trip.max_abs_error
        << " px on " << r.round_trip.windows << " test windows (limit " << tolerance << " px); " << out
        << " not written";
    throw std::runtime_error(msg.str());
  }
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
  bool one_matrix = !spec.networks.empty();  // Flatten -> one linear Dense (schema 1.6)
  for (const auto& net : spec.networks) {
    one_matrix = one_matrix && net.layers.size() == 2 && net.layers[0].kind == formats::LayerKind::kFlatten &&
                 net.layers[1].activation == formats::Activation::kLinear;
  }
  out << "form: "
      << (folded       ? "folded (exact fold of the linear conv stack and dense chain, schema 1.1)"
          : one_matrix ? "linear stack folded to one matrix of the window per network (Flatten -> Dense, schema 1.6)"
                       : "layers (layer by layer)")
      << "\n";
  if (spec.ensemble_size > 1) {
    out << "ensemble: " << spec.ensemble_size << " members of " << spec.networks.size() / spec.ensemble_size
        << " network(s) each, the forecast is their mean (schema 1.6)\n";
  }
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
          << (l.weight_type == formats::WeightType::kFloat16 ? ", fp16 weights"
              : l.weight_type == formats::WeightType::kInt8  ? ", int8 weights (one scale per output)"
                                                             : "");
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
          << (l.weight_layout == formats::WeightLayout::kBlocked16   ? "blocked by 16 channels"
              : l.weight_layout == formats::WeightLayout::kTapPairs4 ? "tap pairs in 4-channel blocks (Cortex-M7 order)"
                                                                     : "plain layout");
      if (!l.kernel_first_row.empty() && l.in > 0 && l.out > 0) {  // schema 1.7
        out << ", trimmed: " << l.kernel_first_row.back() / l.in << " of " << l.bias.size() / l.out * l.window
            << " kernel taps stored";
      }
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
