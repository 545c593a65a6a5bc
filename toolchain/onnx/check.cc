// The importer's checks: windows, the double-precision forecasts of the ONNX graph (the schema's
// pre- and post-processing around EvaluateOnnx), the runtime's forecasts, and `import onnx` itself.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <random>
#include <sstream>

#include "formats/atomic_file.h"
#include "host/clock.h"
#include "host/sha256.h"
#include "host/version.h"
#include "toolchain/export/fold.h"
#include "toolchain/onnx/onnx.h"
#include "trajcast/status.h"

namespace trajcast::onnx_io {
namespace {

// 16-byte aligned bytes (the runtime's model and arena alignment).
struct Aligned {
  explicit Aligned(size_t n) : raw(new uint8_t[n + kArenaAlignment]) {
    const auto p = reinterpret_cast<uintptr_t>(raw.get());
    data = raw.get() + (kArenaAlignment - p % kArenaAlignment) % kArenaAlignment;
  }
  std::unique_ptr<uint8_t[]> raw;
  uint8_t* data;
};

void Check(Status s, const char* what) {
  if (s != Status::kOk) throw std::runtime_error(std::string("the runtime refused the imported model: ") + what + ": " + StatusName(s));
}

// The network input [C][T] of window r (schema Normalization), and the reference position.
void Normalise(const formats::ModelSpec& s, const double* p, size_t channels, std::vector<double>* in) {
  const auto& n = s.normalization;
  const size_t T = s.alpha;
  for (size_t c = 0; c < channels; ++c) {
    const double ref = c < 2 && n.relative_to_last ? p[(T - 1) * channels + c] : 0.0;
    for (size_t t = 0; t < T; ++t) in->push_back((p[t * channels + c] - ref - n.input_mean[c]) / n.input_std[c]);
  }
}

// Pixel position of output value `out` (coordinate c, horizon step s) for window p.
double Denormalise(const formats::ModelSpec& s, const double* p, size_t channels, size_t c, size_t step, double out) {
  const auto& n = s.normalization;
  const size_t T = s.alpha;
  const double last = p[(T - 1) * channels + c];
  double base = n.relative_to_last ? last : 0.0;
  if (n.residual_base == formats::ResidualBase::kConstantVelocity) {
    const double v = (last - p[(T - 1 - n.velocity_span) * channels + c]) / n.velocity_span;
    base = last + static_cast<double>(step + 1) * v;
  }
  return out * n.output_std[c] + n.output_mean[c] + base;
}

}  // namespace

Windows MakeWindows(size_t count, uint32_t alpha, uint32_t channels, uint32_t seed) {
  Windows w;
  w.count = count;
  w.alpha = alpha;
  w.channels = channels;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (size_t r = 0; r < count; ++r) {
    double x = 150 + 950 * u(rng), y = 140 + 120 * u(rng), vx = 16 * u(rng) - 8, vy = 4 * u(rng) - 2;
    double bw = 40 + 160 * u(rng), bh = bw * (0.6 + 0.3 * u(rng));
    for (uint32_t t = 0; t < alpha; ++t) {
      w.px.push_back(static_cast<float>(x));
      w.px.push_back(static_cast<float>(y));
      if (channels == 4) {
        w.px.push_back(static_cast<float>(bw));
        w.px.push_back(static_cast<float>(bh));
      }
      vx += 0.6 * (u(rng) - 0.5);
      vy += 0.3 * (u(rng) - 0.5);
      x += vx;
      y += vy;
      bw *= 1 + 0.01 * (u(rng) - 0.3);
      bh *= 1 + 0.01 * (u(rng) - 0.3);
    }
  }
  return w;
}

// long: the three strategies' forecasts (joint / independent in one batch, iterative rolled out) and the ensemble mean
std::vector<double> ReferenceForecasts(const std::vector<uint8_t>& bytes, const OnnxModel& model, const Windows& w) {
  const formats::ModelSpec& s = model.spec;
  const size_t C = w.channels, T = s.alpha, H = s.beta - s.alpha, K = s.ensemble_size;
  std::vector<double> out(w.count * 2 * H, 0.0);
  std::vector<double> px(w.px.begin(), w.px.end());
  if (s.strategy != Strategy::kIterative) {
    std::vector<double> in;
    for (size_t r = 0; r < w.count; ++r) Normalise(s, &px[r * T * C], C, &in);
    const auto outputs = EvaluateOnnx(bytes, in, w.count, C, T);
    for (size_t j = 0; j < outputs.size(); ++j) {
      const formats::NetworkSpec& net = s.networks[j];
      const size_t F = 2 * net.output_steps;
      for (size_t r = 0; r < w.count; ++r)
        for (size_t k = 0; k < F; ++k) {
          const size_t step = net.first_step + k / 2;
          out[r * 2 * H + 2 * step + k % 2] += Denormalise(s, &px[r * T * C], C, k % 2, step, outputs[j][r * F + k]) / K;
        }
    }
    return out;
  }
  // Iterative: each member rolls out on its own (output j of the graph), the forecast is the mean.
  for (size_t m = 0; m < K; ++m) {
    std::vector<double> win = px;  // [count][T][C], shifted each step
    for (size_t step = 0; step < H; ++step) {
      std::vector<double> in;
      for (size_t r = 0; r < w.count; ++r) Normalise(s, &win[r * T * C], C, &in);
      const std::vector<double> o = EvaluateOnnx(bytes, in, w.count, C, T)[m];
      for (size_t r = 0; r < w.count; ++r) {
        double* p = &win[r * T * C];
        double next[2];
        for (size_t c = 0; c < 2; ++c) next[c] = Denormalise(s, p, C, c, 0, o[r * 2 + c]);
        std::memmove(p, p + C, (T - 1) * C * sizeof(double));
        for (size_t c = 0; c < 2; ++c) p[(T - 1) * C + c] = next[c];
        for (size_t c = 0; c < 2; ++c) out[r * 2 * H + 2 * step + c] += next[c] / K;
      }
    }
  }
  return out;
}

std::vector<float> RuntimeForecasts(const std::vector<uint8_t>& model_file, const Windows& w, KernelPath path) {
  Aligned m(model_file.size());
  std::memcpy(m.data, model_file.data(), model_file.size());
  size_t arena_bytes = 0;
  Check(Forecaster::RequiredArenaBytes(m.data, model_file.size(), 1, &arena_bytes), "RequiredArenaBytes");
  Aligned arena(arena_bytes);
  Forecaster fc;
  Check(fc.Init(m.data, model_file.size(), arena.data, arena_bytes, 1, path), "Init");
  const size_t H = fc.info().horizon, C = w.channels;
  if (fc.info().input_channels != C || fc.info().alpha != w.alpha) throw std::runtime_error("the windows do not fit the model");
  std::vector<float> out(w.count * 2 * H);
  for (size_t r = 0; r < w.count; ++r) {
    const float* p = &w.px[r * w.alpha * C];
    for (uint32_t t = 0; t < w.alpha; ++t) {
      const float* q = p + t * C;
      Check(C == 4 ? fc.ObserveBox(1, t, q[0], q[1], q[2], q[3]) : fc.Observe(1, t, q[0], q[1]), "Observe");
    }
    Check(fc.Forecast(1, &out[r * 2 * H], 2 * H), "Forecast");
    Check(fc.Remove(1), "Remove");
  }
  return out;
}

Comparison Compare(const std::vector<float>& got, const std::vector<double>& want, const Windows& w) {
  Comparison cmp;
  const size_t per = want.size() / std::max<size_t>(w.count, 1);
  for (size_t r = 0; r < w.count; ++r) {
    const float* last = &w.px[(r * w.alpha + w.alpha - 1) * w.channels];
    double scale = 0, err = 0;
    for (size_t k = 0; k < per; ++k) {
      scale = std::max(scale, std::fabs(want[r * per + k] - last[k % 2]));
      const double e = std::fabs(static_cast<double>(got[r * per + k]) - want[r * per + k]);
      err = std::isnan(e) ? INFINITY : std::max(err, e);
    }
    cmp.max_abs_px = std::max(cmp.max_abs_px, err);
    cmp.max_relative = std::max(cmp.max_relative, err / std::max(scale, 1e-9));
  }
  return cmp;
}

namespace {

std::string Describe(const formats::ModelSpec& s) {
  std::ostringstream o;
  const auto& net = s.networks[0];
  for (size_t i = 0; i < net.layers.size(); ++i) {
    const auto& l = net.layers[i];
    o << (i ? ", " : "");
    switch (l.kind) {
      case formats::LayerKind::kConv1D: o << "Conv1D " << l.in << "->" << l.out << " k" << l.kernel_size; break;
      case formats::LayerKind::kDense: o << "Dense " << l.in << "->" << l.out; break;
      case formats::LayerKind::kGlobalMaxPool1D: o << "GlobalMaxPool1D"; break;
      case formats::LayerKind::kFlatten: o << "Flatten"; break;
      case formats::LayerKind::kFoldedConvPool: o << "FoldedConvPool"; break;
    }
    if (l.kind == formats::LayerKind::kConv1D || l.kind == formats::LayerKind::kDense) o << " " << formats::ActivationName(l.activation);
  }
  return o.str();
}

std::vector<uint8_t> ReadBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot open");
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

}  // namespace

std::vector<uint8_t> BuildModel(const OnnxModel& model, bool fold, std::vector<std::string>* lines) {
  formats::ModelSpec spec = model.spec;
  auto& p = spec.provenance;
  p.tool_version = kToolVersion;
  p.created_utc = host::UtcNow();
  if (p.method.empty()) p.method = "onnx_import";
  if (p.settings_json.empty()) {
    p.settings_json = nlohmann::json{{"onnx", model.name}, {"onnx_sha256", model.sha256}, {"producer", model.producer}, {"opset", model.opset}}
                          .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  }
  std::sort(p.metrics.begin(), p.metrics.end());
  lines->push_back("read " + model.name + ": opset " + std::to_string(model.opset) + ", producer '" + model.producer + "', " +
                   formats::StrategyName(spec.strategy) + ", " + std::to_string(spec.networks.size()) + " network(s) (" +
                   Describe(spec) + ")");
  if (fold && exporter::CanFold(spec)) {
    spec = exporter::FoldModel(spec, exporter::FoldOptions{});  // as `trajcast export` does (fp32 kernels)
    lines->push_back("linear: folded exactly as `trajcast export` folds (" + Describe(spec) + ")");
  }
  exporter::PackConvLayers(&spec, formats::WeightLayout::kBlocked16);
  try {
    return formats::BuildModelFile(spec);
  } catch (const std::exception& e) {
    throw std::runtime_error(model.name + ": the runtime refuses the mapped model (" + e.what() + ")");
  }
}

// `trajcast import onnx`.
std::vector<std::string> ImportOnnxFile(const ImportOptions& o) {
  const std::vector<uint8_t> bytes = ReadBytes(o.model);
  nlohmann::json meta;
  if (!o.meta.empty()) {
    const std::vector<uint8_t> text = ReadBytes(o.meta);
    meta = nlohmann::json::parse(text.begin(), text.end(), nullptr, false);
    if (meta.is_discarded() || !meta.is_object()) throw std::runtime_error(o.meta + ": not a JSON object");
  }
  OnnxModel model = ReadOnnx(bytes, o.model, o.meta.empty() ? nullptr : &meta);
  std::vector<std::string> lines;
  const std::vector<uint8_t> file = BuildModel(model, !o.no_fold, &lines);
  const formats::ModelSpec& spec = model.spec;
  const Windows w = MakeWindows(o.windows, spec.alpha, model.input_channels, 1);
  const std::vector<double> want = ReferenceForecasts(bytes, model, w);
  Comparison worst;
  std::string paths;
  for (KernelPath k : {KernelPath::kScalar, KernelPath::kAvx2, KernelPath::kAvx512, KernelPath::kNeon, KernelPath::kCortexM7}) {
    if (!Forecaster::KernelPathAvailable(k)) continue;
    const Comparison c = Compare(RuntimeForecasts(file, w, k), want, w);
    worst.max_abs_px = std::max(worst.max_abs_px, c.max_abs_px);
    worst.max_relative = std::max(worst.max_relative, c.max_relative);
    paths += (paths.empty() ? "" : ", ") + std::string(Forecaster::KernelPathName(k));
  }
  std::ostringstream line;
  line << "check: runtime (" << paths << ") vs the ONNX graph in double on " << w.count << " windows: max relative error "
       << worst.max_relative << " (max abs " << worst.max_abs_px << " px), limit " << o.tolerance;
  if (!(worst.max_relative <= o.tolerance)) throw std::runtime_error(o.model + ": " + line.str() + ": FAILED; " + o.out + " not written");
  lines.push_back(line.str() + ": OK");
  formats::WriteFileAtomically(o.out, file);
  lines.push_back("wrote " + o.out + " (" + std::to_string(file.size()) + " bytes)");
  return lines;
}

}  // namespace trajcast::onnx_io
