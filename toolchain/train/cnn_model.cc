#include "toolchain/train/cnn_model.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "formats/atomic_file.h"
#include "toolchain/train/metrics.h"
#include "toolchain/train/windows.h"

namespace trajcast::train {
namespace {

using Index = Eigen::Index;
using Json = nlohmann::json;

constexpr char kMagic[4] = {'T', 'C', 'C', 'K'};
// Version 2 stores each best network's parameters only (no Adam moments; none when they equal
// the current network's) and no current network for one that has stopped; version 1 stored
// both sets in full. Both are read.
constexpr uint32_t kCheckpointVersion = 2;

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Columns [2*first, 2*(first+steps)) of m.
Matrix Cols(const Matrix& m, uint32_t first, uint32_t steps) {
  return m.middleCols(2 * static_cast<Index>(first), 2 * static_cast<Index>(steps));
}

Json ConfigToJson(const nn::CnnConfig& c) {
  return {{"filters", c.filters},
          {"kernel", c.kernel},
          {"dense", c.dense},
          {"input_steps", c.input_steps},
          {"input_channels", c.input_channels},
          {"output_steps", c.output_steps},
          {"activation", formats::ActivationName(c.activation)}};
}

nn::CnnConfig ConfigFromJson(const Json& j) {
  nn::CnnConfig c;
  c.filters = j.at("filters").get<std::vector<uint32_t>>();
  c.kernel = j.at("kernel");
  c.dense = j.at("dense").get<std::vector<uint32_t>>();
  c.input_steps = j.at("input_steps");
  c.input_channels = j.value("input_channels", 2u);  // absent before box inputs
  c.output_steps = j.at("output_steps");
  c.activation = formats::ParseActivation(j.at("activation").get<std::string>());
  return c;
}

}  // namespace

Json NormalizationToJson(const formats::NormalizationSpec& n) {
  return {{"relative_to_last", n.relative_to_last}, {"input_mean", n.input_mean}, {"input_std", n.input_std},
          {"output_mean", n.output_mean}, {"output_std", n.output_std}};
}

formats::NormalizationSpec NormalizationFromJson(const Json& j) {
  formats::NormalizationSpec n;
  n.relative_to_last = j.at("relative_to_last");
  n.input_mean = j.at("input_mean").get<std::vector<float>>();
  n.input_std = j.at("input_std").get<std::vector<float>>();
  n.output_mean = j.at("output_mean");
  n.output_std = j.at("output_std");
  return n;
}

Matrix PredictWith(CnnStrategy strategy, uint32_t alpha, uint32_t horizon, const formats::NormalizationSpec& norm,
                   const ResidualBase& residual, const std::vector<const nn::Cnn*>& nets, const std::vector<uint32_t>& first_step,
                   const Matrix& past, const Matrix& box) {
  if (past.cols() != 2 * static_cast<Index>(alpha)) {
    throw std::runtime_error("cnn: expected " + std::to_string(alpha) + " past steps");
  }
  Matrix out(past.rows(), 2 * static_cast<Index>(horizon));
  if (strategy == CnnStrategy::kIterative) {
    // The rollout cannot produce box sizes for the steps it appends.
    if (InputChannels(norm) != 2) throw std::runtime_error("cnn: the iterative strategy takes no box inputs");
    Matrix window = past;
    for (uint32_t s = 0; s < horizon; ++s) {
      const Matrix step =
          DenormalizeOutputs(norm, window, nets.at(0)->Forward(NormalizeInputs(norm, window)), residual, 0);
      out.middleCols(2 * static_cast<Index>(s), 2) = step.leftCols(2);
      if (alpha > 1) {
        Matrix shifted(window.rows(), window.cols());
        shifted.leftCols(window.cols() - 2) = window.rightCols(window.cols() - 2);
        shifted.rightCols(2) = step.leftCols(2);
        window.swap(shifted);
      } else {
        window = step.leftCols(2);
      }
    }
    return out;
  }
  const Matrix in = NormalizeInputs(norm, past, box);
  for (size_t i = 0; i < nets.size(); ++i) {
    const Matrix p = DenormalizeOutputs(norm, past, nets[i]->Forward(in), residual, first_step[i]);
    out.middleCols(2 * static_cast<Index>(first_step[i]), p.cols()) = p;
  }
  return out;
}

Matrix CnnForecaster::Predict(const Matrix& past, const Matrix& box) const {
  std::vector<const nn::Cnn*> p;
  for (const auto& n : nets) p.push_back(&n);
  return PredictWith(strategy, alpha, horizon(), normalization, residual, p, first_step, past, box);
}

formats::ModelSpec CnnForecaster::ToModelSpec() const {
  formats::ModelSpec spec;
  spec.alpha = alpha;
  spec.beta = beta;
  spec.strategy = strategy;
  for (size_t i = 0; i < nets.size(); ++i) spec.networks.push_back(nets[i].ToNetworkSpec(first_step[i]));
  spec.normalization = normalization;
  if (box_inputs()) spec.input_features = formats::BoxInputFeatures();  // schema 1.3
  // The runtime adds the same constant-velocity base (schema Normalization.residual_base).
  if (residual.constant_velocity) {
    spec.normalization.residual_base = formats::ResidualBase::kConstantVelocity;
    spec.normalization.velocity_span = residual.velocity_span;
  }
  return spec;
}

// ---------------------------------------------------------------- checkpoint container

namespace {

void WriteU32(std::ostream& o, uint32_t v) { o.write(reinterpret_cast<const char*>(&v), 4); }
void WriteU64(std::ostream& o, uint64_t v) { o.write(reinterpret_cast<const char*>(&v), 8); }
uint32_t ReadU32(std::istream& i, const std::string& path) {
  uint32_t v = 0;
  if (!i.read(reinterpret_cast<char*>(&v), 4)) throw std::runtime_error(path + ": truncated checkpoint");
  return v;
}
uint64_t ReadU64(std::istream& i, const std::string& path) {
  uint64_t v = 0;
  if (!i.read(reinterpret_cast<char*>(&v), 8)) throw std::runtime_error(path + ": truncated checkpoint");
  return v;
}

// The parameters of a network, in Parameters() order (read only; Parameters() is not const).
std::vector<float> FlatParameters(const nn::Cnn& n) {
  std::vector<float> out;
  out.reserve(n.num_parameters());
  for (const nn::ParamView& v : const_cast<nn::Cnn&>(n).Parameters()) out.insert(out.end(), v.data, v.data + v.size);
  return out;
}

uint64_t Fnv1a(const void* data, size_t size) {
  uint64_t h = 0xcbf29ce484222325ULL;
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) h = (h ^ p[i]) * 0x100000001b3ULL;
  return h;
}

// Version 2, after the header: u32 network count, then per network
//   best:    u8 1 = its parameters (u64 count, floats, u64 FNV-1a of the floats),
//            u8 2 = equal to the current network below (nothing stored)
//   current: u8 0 = absent (the network has stopped: it never trains again),
//            u8 1 = nn::Cnn's own stream (parameters, Adam moments and step)
// A best network is rebuilt from its header "config" and these parameters (resuming never
// needs its Adam state: it is only evaluated and exported).
enum : uint8_t { kBestParams = 1, kBestIsCurrent = 2, kCurrentAbsent = 0, kCurrentFull = 1 };

std::string Serialize(const Json& header, const std::vector<const nn::Cnn*>& best,
                      const std::vector<const nn::Cnn*>& current) {
  std::ostringstream o(std::ios::binary);
  o.write(kMagic, 4);
  WriteU32(o, kCheckpointVersion);
  const std::string text = header.dump();
  WriteU64(o, text.size());
  o.write(text.data(), static_cast<std::streamsize>(text.size()));
  WriteU32(o, static_cast<uint32_t>(best.size()));
  for (size_t i = 0; i < best.size(); ++i) {
    const nn::Cnn* cur = i < current.size() ? current[i] : nullptr;
    const std::vector<float> b = FlatParameters(*best[i]);
    if (cur != nullptr && FlatParameters(*cur) == b) {
      o.put(static_cast<char>(kBestIsCurrent));
    } else {
      o.put(static_cast<char>(kBestParams));
      WriteU64(o, b.size());
      o.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size() * sizeof(float)));
      WriteU64(o, Fnv1a(b.data(), b.size() * sizeof(float)));
    }
    o.put(static_cast<char>(cur != nullptr ? kCurrentFull : kCurrentAbsent));
    if (cur != nullptr) cur->Save(o);
  }
  return o.str();
}

struct Raw {
  Json header;
  std::vector<nn::Cnn> best, current;  // current: empty, or one per network (copies of best where absent)
  std::vector<bool> current_stored;
  uint32_t version = 0;
  std::string rest;  // the bytes after the header (networks), for header rewrites
};

// A network of `config` holding `params`.
nn::Cnn WithParameters(const nn::CnnConfig& config, const std::vector<float>& params) {
  nn::Cnn n(config, 0);
  if (n.num_parameters() != params.size()) throw std::runtime_error("parameter count does not match its config");
  size_t at = 0;
  for (const nn::ParamView& v : n.Parameters()) {
    std::copy(params.begin() + static_cast<std::ptrdiff_t>(at), params.begin() + static_cast<std::ptrdiff_t>(at + v.size), v.data);
    at += v.size;
  }
  return n;
}

void ReadNetworksV2(std::istream& in, const std::string& path, Raw* raw) {
  const uint32_t nb = ReadU32(in, path);
  if (nb == 0 || nb > 64) throw std::runtime_error(path + ": corrupt network count");
  const Json& nets = raw->header.at("nets");
  if (nets.size() != nb) throw std::runtime_error(path + ": header and file disagree on the network count");
  for (uint32_t i = 0; i < nb; ++i) {
    const int best_tag = in.get();
    std::vector<float> params;
    if (best_tag == kBestParams) {
      const uint64_t n = ReadU64(in, path);
      if (n > (1ull << 31)) throw std::runtime_error(path + ": corrupt parameter count");
      params.resize(n);
      if (!in.read(reinterpret_cast<char*>(params.data()), static_cast<std::streamsize>(n * sizeof(float)))) {
        throw std::runtime_error(path + ": truncated checkpoint");
      }
      if (ReadU64(in, path) != Fnv1a(params.data(), params.size() * sizeof(float))) {
        throw std::runtime_error(path + ": network " + std::to_string(i) + ": checksum mismatch (corrupt checkpoint)");
      }
    } else if (best_tag != kBestIsCurrent) {
      throw std::runtime_error(path + (best_tag < 0 ? ": truncated checkpoint" : ": corrupt network record"));
    }
    const int cur_tag = in.get();
    if (cur_tag != kCurrentFull && cur_tag != kCurrentAbsent) {
      throw std::runtime_error(path + (cur_tag < 0 ? ": truncated checkpoint" : ": corrupt network record"));
    }
    std::optional<nn::Cnn> current;
    if (cur_tag == kCurrentFull) current.emplace(nn::Cnn::Load(in));
    if (best_tag == kBestIsCurrent) {
      if (!current) throw std::runtime_error(path + ": corrupt network record (best refers to an absent network)");
      raw->best.push_back(*current);
    } else {
      raw->best.push_back(WithParameters(ConfigFromJson(nets[i].at("config")), params));
    }
    raw->current_stored.push_back(current.has_value());
    raw->current.push_back(current ? std::move(*current) : raw->best.back());
  }
}

Raw ReadRaw(const std::string& path, bool with_current, bool keep_rest) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open checkpoint");
  char magic[4];
  if (!in.read(magic, 4) || std::memcmp(magic, kMagic, 4) != 0) {
    throw std::runtime_error(path + ": not a trajcast CNN checkpoint (bad magic)");
  }
  const uint32_t version = ReadU32(in, path);
  if (version != 1 && version != kCheckpointVersion) {
    throw std::runtime_error(path + ": checkpoint version " + std::to_string(version) + " is not supported");
  }
  const uint64_t len = ReadU64(in, path);
  if (len > (1ull << 30)) throw std::runtime_error(path + ": corrupt checkpoint header length");
  std::string text(len, '\0');
  if (!in.read(text.data(), static_cast<std::streamsize>(len))) throw std::runtime_error(path + ": truncated checkpoint");
  Raw raw;
  raw.version = version;
  try {
    raw.header = Json::parse(text);
  } catch (const Json::exception& e) {
    throw std::runtime_error(path + ": corrupt checkpoint header: " + e.what());
  }
  if (keep_rest) {
    std::ostringstream rest;
    rest << in.rdbuf();
    raw.rest = rest.str();
    return raw;
  }
  try {
    if (version == kCheckpointVersion) {
      ReadNetworksV2(in, path, &raw);
      if (!with_current) raw.current.clear();
      return raw;
    }
    const uint32_t nb = ReadU32(in, path);
    if (nb == 0 || nb > 64) throw std::runtime_error(path + ": corrupt network count");
    for (uint32_t i = 0; i < nb; ++i) raw.best.push_back(nn::Cnn::Load(in));
    if (with_current) {
      const uint32_t nc = ReadU32(in, path);
      if (nc > 64) throw std::runtime_error("corrupt network count");
      for (uint32_t i = 0; i < nc; ++i) raw.current.push_back(nn::Cnn::Load(in));
      raw.current_stored.assign(raw.current.size(), true);
    }
  } catch (const Json::exception& e) {
    throw std::runtime_error(path + ": checkpoint header: " + e.what());
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    throw std::runtime_error(what.rfind(path, 0) == 0 ? what : path + ": " + what);
  }
  return raw;
}

}  // namespace

void SaveCheckpoint(const std::string& path, const CnnCheckpoint& ckpt) {
  std::vector<const nn::Cnn*> best, current;
  for (const auto& n : ckpt.best.nets) best.push_back(&n);
  for (const auto& n : ckpt.current) current.push_back(&n);
  formats::WriteFileAtomically(path, Serialize(ckpt.header, best, current));
}

CnnCheckpoint LoadCheckpoint(const std::string& path, bool with_current) {
  Raw raw = ReadRaw(path, with_current, false);
  CnnCheckpoint c;
  c.header = raw.header;
  try {
    const Json& h = c.header;
    if (h.at("format") != "trajcast-cnn-checkpoint") throw std::runtime_error("not a CNN checkpoint");
    c.best.strategy = ParseStrategy(h.at("strategy"));
    c.best.alpha = h.at("alpha");
    c.best.beta = h.at("beta");
    c.best.normalization = NormalizationFromJson(h.at("normalization"));
    if (h.contains("residual")) {
      c.best.residual.constant_velocity = h.at("residual").at("base") == "constant_velocity";
      c.best.residual.velocity_span = h.at("residual").at("velocity_span");
    }
    for (const auto& n : h.at("nets")) c.best.first_step.push_back(n.at("first_step"));
  } catch (const Json::exception& e) {
    throw std::runtime_error(path + ": checkpoint header: " + e.what());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  if (c.best.first_step.size() != raw.best.size()) {
    throw std::runtime_error(path + ": header lists " + std::to_string(c.best.first_step.size()) +
                             " networks, file holds " + std::to_string(raw.best.size()));
  }
  if (c.best.alpha == 0 || c.best.alpha >= c.best.beta) throw std::runtime_error(path + ": bad alpha/beta");
  for (size_t i = 0; i < raw.best.size(); ++i) {
    const auto& cfg = raw.best[i].config();
    const uint32_t end = c.best.first_step[i] + cfg.output_steps;
    if (cfg.input_steps != c.best.alpha || end > c.best.horizon() ||
        cfg.input_channels != c.best.normalization.input_mean.size() ||
        c.best.normalization.input_std.size() != c.best.normalization.input_mean.size() ||
        (c.best.strategy == CnnStrategy::kIterative && cfg.output_steps != 1)) {
      throw std::runtime_error(path + ": network " + std::to_string(i) + " does not fit alpha/beta/strategy");
    }
  }
  c.best.nets = std::move(raw.best);
  c.current = std::move(raw.current);
  return c;
}

void UpdateCheckpointHeader(const std::string& path, const Json& header) {
  Raw raw = ReadRaw(path, false, true);
  std::ostringstream o(std::ios::binary);
  o.write(kMagic, 4);
  WriteU32(o, raw.version);  // the networks after the header stay in their version's layout
  const std::string text = header.dump();
  WriteU64(o, text.size());
  o.write(text.data(), static_cast<std::streamsize>(text.size()));
  o.write(raw.rest.data(), static_cast<std::streamsize>(raw.rest.size()));
  formats::WriteFileAtomically(path, o.str());
}

// ---------------------------------------------------------------- training

namespace {

struct NetJob {
  uint32_t first_step = 0, steps = 0;
  Matrix in, tgt;          // training samples, normalised
  Matrix val_in, val_tgt;  // validation samples, normalised (one-step ones for iterative)
  std::unique_ptr<nn::Cnn> current, best;
  double best_val = std::numeric_limits<double>::infinity();
  int best_epoch = -1;
  uint32_t bad_epochs = 0;
  bool stopped = false;
  Json history = Json::array();
};

// Iterative: one-step samples from every offset o of every window: past [o, o+alpha), target
// o+alpha, from a series [n][2*beta].
void OneStepSamples(const Matrix& series, uint32_t alpha, uint32_t horizon, Matrix* past, Matrix* next) {
  const Index n = series.rows();
  past->resize(n * horizon, 2 * static_cast<Index>(alpha));
  next->resize(n * horizon, 2);
  for (Index r = 0; r < n; ++r) {
    for (uint32_t o = 0; o < horizon; ++o) {
      const Index row = r * horizon + o;
      past->row(row) = series.row(r).segment(2 * static_cast<Index>(o), 2 * static_cast<Index>(alpha));
      next->row(row) = series.row(r).segment(2 * static_cast<Index>(o + alpha), 2);
    }
  }
}

uint64_t MixSeed(uint64_t a, uint64_t b) {
  uint64_t s = a ^ (b * 0x9E3779B97F4A7C15ull);
  return SplitMix64(&s);
}

}  // namespace

CnnTrainResult TrainCnn(CnnStrategy strategy, const CnnTrainOptions& options, const TrainData& data,
                        const std::string& checkpoint_path, const Json& run_info, bool resume,
                        const ProgressFn& progress) {
  const double t_start = Now();
  const uint32_t alpha = static_cast<uint32_t>(data.train_past.cols() / 2);
  const uint32_t horizon = static_cast<uint32_t>(data.train_future.cols() / 2);
  const uint32_t beta = alpha + horizon;
  if (options.epochs == 0 || options.batch == 0) throw std::runtime_error("epochs and batch must be >= 1");
  if (data.train_past.rows() == 0 || data.val_past.rows() == 0) throw std::runtime_error("no training or validation windows");
  const bool box = options.box_inputs;
  if (box && strategy == CnnStrategy::kIterative) {
    throw std::runtime_error("iterative: box inputs (--inputs xywh) cannot be used: the rollout appends positions "
                             "only, never box sizes (use --inputs xy or another strategy)");
  }
  if (box && (data.train_box.rows() != data.train_past.rows() || data.train_box.cols() != data.train_past.cols() ||
              data.val_box.rows() != data.val_past.rows() || data.val_box.cols() != data.val_past.cols())) {
    throw std::runtime_error("box inputs: the training data carry no box sizes");
  }
  Matrix train_box = box ? data.train_box : Matrix();

  // Samples and normalisation of this strategy.
  Matrix train_series(data.train_past.rows(), 2 * static_cast<Index>(beta));
  train_series << data.train_past, data.train_future;
  Matrix val_series(data.val_past.rows(), 2 * static_cast<Index>(beta));
  val_series << data.val_past, data.val_future;
  if (options.flip) {
    // Mirror every training window left-right about its last observed x.
    Matrix flipped = train_series;
    for (Index r = 0; r < flipped.rows(); ++r) {
      const float x0 = train_series(r, 2 * (static_cast<Index>(alpha) - 1));
      for (Index k = 0; k < flipped.cols(); k += 2) flipped(r, k) = 2.0f * x0 - train_series(r, k);
    }
    Matrix both(2 * train_series.rows(), train_series.cols());
    both << train_series, flipped;
    train_series.swap(both);
    if (box) {  // a mirrored box keeps its width and height
      Matrix boxes(2 * train_box.rows(), train_box.cols());
      boxes << train_box, train_box;
      train_box.swap(boxes);
    }
  }
  const Matrix train_past = train_series.leftCols(2 * static_cast<Index>(alpha));
  const Matrix train_future = train_series.rightCols(2 * static_cast<Index>(horizon));
  Matrix s_past, s_future, v_past, v_future;
  if (strategy == CnnStrategy::kIterative) {
    OneStepSamples(train_series, alpha, horizon, &s_past, &s_future);
    OneStepSamples(val_series, alpha, horizon, &v_past, &v_future);
  } else {
    s_past = train_past;
    s_future = train_future;
    v_past = data.val_past;
    v_future = data.val_future;
  }
  const ResidualBase& residual = options.residual;
  const Matrix v_box = box ? data.val_box : Matrix();
  const formats::NormalizationSpec norm =
      FitNormalization(options.relative, s_past, s_future, residual, options.isotropic_loss, train_box);
  const Matrix in = NormalizeInputs(norm, s_past, train_box), tgt = NormalizeTargets(norm, s_past, s_future, residual);
  const Matrix val_in = NormalizeInputs(norm, v_past, v_box),
               val_tgt = NormalizeTargets(norm, v_past, v_future, residual);

  std::vector<NetJob> jobs;
  if (strategy == CnnStrategy::kIndependent) {
    if (options.blocks == 0 || options.blocks > horizon) throw std::runtime_error("--blocks must be in [1, horizon]");
    const uint32_t len = (horizon + options.blocks - 1) / options.blocks;
    for (uint32_t first = 0; first < horizon; first += len) {
      NetJob j;
      j.first_step = first;
      j.steps = std::min(len, horizon - first);
      jobs.push_back(std::move(j));
    }
  } else {
    NetJob j;
    j.steps = strategy == CnnStrategy::kIterative ? 1 : horizon;
    jobs.push_back(std::move(j));
  }
  for (size_t i = 0; i < jobs.size(); ++i) {
    NetJob& j = jobs[i];
    j.in = in;
    j.val_in = val_in;
    if (strategy == CnnStrategy::kIndependent) {
      j.tgt = Cols(tgt, j.first_step, j.steps);
      j.val_tgt = Cols(val_tgt, j.first_step, j.steps);
    } else {
      j.tgt = tgt;
      j.val_tgt = val_tgt;
    }
  }

  Json header;
  header["format"] = "trajcast-cnn-checkpoint";
  header["strategy"] = StrategyName(strategy);
  header["alpha"] = alpha;
  header["beta"] = beta;
  header["normalization"] = NormalizationToJson(norm);
  header["inputs"] = box ? "xywh" : "xy";
  header["residual"] = {{"base", residual.constant_velocity ? "constant_velocity" : "none"},
                        {"velocity_span", residual.velocity_span}};
  for (const auto& [k, v] : run_info.items()) header[k] = v;
  uint32_t epochs_done = 0;
  bool resumed = false;

  if (resume && std::filesystem::exists(checkpoint_path)) {
    CnnCheckpoint ck = LoadCheckpoint(checkpoint_path, true);
    if (ck.header.value("fingerprint", Json()) != run_info.value("fingerprint", Json())) {
      throw std::runtime_error(checkpoint_path + ": was written with other data or settings; cannot --resume "
                               "(delete it or train into another --out)");
    }
    if (ck.current.size() != jobs.size() || ck.best.nets.size() != jobs.size()) {
      throw std::runtime_error(checkpoint_path + ": network count differs; cannot --resume");
    }
    const Json& nets = ck.header.at("nets");
    for (size_t i = 0; i < jobs.size(); ++i) {
      NetJob& j = jobs[i];
      j.current = std::make_unique<nn::Cnn>(std::move(ck.current[i]));
      j.best = std::make_unique<nn::Cnn>(std::move(ck.best.nets[i]));
      j.best_val = nets[i].at("best_val_mse").is_null() ? std::numeric_limits<double>::infinity()
                                                         : nets[i].at("best_val_mse").get<double>();
      j.best_epoch = nets[i].at("best_epoch");
      j.bad_epochs = nets[i].at("bad_epochs");
      j.stopped = nets[i].at("stopped");
      j.history = nets[i].at("history");
    }
    epochs_done = ck.header.at("epochs_done");
    resumed = true;
  } else {
    for (size_t i = 0; i < jobs.size(); ++i) {
      nn::CnnConfig cfg = options.cnn;
      cfg.input_steps = alpha;
      cfg.input_channels = box ? 4 : 2;
      cfg.output_steps = jobs[i].steps;
      jobs[i].current = std::make_unique<nn::Cnn>(cfg, MixSeed(options.seed, 100 * static_cast<uint64_t>(strategy) + i));
      jobs[i].best = std::make_unique<nn::Cnn>(*jobs[i].current);
    }
  }
  for (auto& j : jobs) j.current->set_num_threads(options.threads);

  auto write_checkpoint = [&](bool done) {
    Json nets = Json::array();
    for (const auto& j : jobs) {
      nets.push_back({{"first_step", j.first_step}, {"output_steps", j.steps}, {"best_val_mse", j.best_val},
                      {"best_epoch", j.best_epoch}, {"bad_epochs", j.bad_epochs}, {"stopped", j.stopped},
                      {"history", j.history}, {"config", ConfigToJson(j.current->config())}});
    }
    header["nets"] = nets;
    header["epochs_done"] = epochs_done;
    header["epochs"] = options.epochs;
    header["done"] = done;
    std::vector<const nn::Cnn*> best, current;
    for (const auto& j : jobs) {
      best.push_back(j.best.get());
      current.push_back(j.stopped ? nullptr : j.current.get());  // a stopped network never trains again
    }
    formats::WriteFileAtomically(checkpoint_path, Serialize(header, best, current));
  };

  const double t_loop = Now();
  const uint32_t first_epoch = epochs_done;
  for (uint32_t epoch = epochs_done + 1; epoch <= options.epochs; ++epoch) {
    size_t active = 0, total_batches = 0;
    for (const auto& j : jobs) {
      if (j.stopped) continue;
      ++active;
      size_t samples = static_cast<size_t>(j.in.rows());
      if (strategy == CnnStrategy::kIterative && options.iterative_offsets > 0 && options.iterative_offsets < horizon) {
        samples = static_cast<size_t>(train_past.rows()) * options.iterative_offsets;
      }
      total_batches += (samples + options.batch - 1) / options.batch;
    }
    if (active == 0) break;
    ProgressInfo info;
    info.label = StrategyName(strategy);
    info.epoch = epoch;
    info.epochs = options.epochs;
    info.batches = total_batches;
    const double t_epoch = Now();
    double last_val = -1;
    for (size_t ji = 0; ji < jobs.size(); ++ji) {
      NetJob& j = jobs[ji];
      if (j.stopped) continue;
      std::vector<size_t> order;
      const uint64_t epoch_seed = MixSeed(MixSeed(options.seed, epoch), 1000 * static_cast<uint64_t>(strategy) + ji);
      if (strategy == CnnStrategy::kIterative && options.iterative_offsets > 0 &&
          options.iterative_offsets < horizon) {
        // K distinct offsets per window, re-drawn every epoch.
        std::vector<size_t> offsets(horizon);
        for (Index w = 0; w < train_past.rows(); ++w) {
          for (size_t o = 0; o < offsets.size(); ++o) offsets[o] = o;
          SeededShuffle(&offsets, MixSeed(epoch_seed, static_cast<uint64_t>(w) + 1));
          for (uint32_t k = 0; k < options.iterative_offsets; ++k) {
            order.push_back(static_cast<size_t>(w) * horizon + offsets[k]);
          }
        }
      } else {
        order.resize(static_cast<size_t>(j.in.rows()));
        for (size_t i = 0; i < order.size(); ++i) order[i] = i;
      }
      SeededShuffle(&order, epoch_seed);
      nn::AdamOptions adam;
      adam.lr = options.lr;
      adam.weight_decay = options.weight_decay;
      double loss_sum = 0;
      size_t seen = 0;
      Matrix bx, by;
      for (size_t start = 0; start < order.size(); start += options.batch) {
        const size_t b = std::min<size_t>(options.batch, order.size() - start);
        bx.resize(static_cast<Index>(b), j.in.cols());
        by.resize(static_cast<Index>(b), j.tgt.cols());
        for (size_t k = 0; k < b; ++k) {
          bx.row(static_cast<Index>(k)) = j.in.row(static_cast<Index>(order[start + k]));
          by.row(static_cast<Index>(k)) = j.tgt.row(static_cast<Index>(order[start + k]));
        }
        const float loss = j.current->TrainStep(bx, by, adam);
        if (!std::isfinite(loss)) {
          throw std::runtime_error(std::string(StrategyName(strategy)) + ": training loss is not finite at epoch " +
                                   std::to_string(epoch) + " (lower --lr or use --normalize relative)");
        }
        loss_sum += static_cast<double>(loss) * static_cast<double>(b);
        seen += b;
        ++info.batch;
        if (progress && (info.batch % 16 == 0 || info.batch == info.batches)) {
          info.running_loss = loss_sum / static_cast<double>(seen);
          const double done_frac = (static_cast<double>(epoch - 1 - first_epoch) +
                                    static_cast<double>(info.batch) / static_cast<double>(info.batches));
          info.elapsed_seconds = Now() - t_loop;
          info.eta_seconds = done_frac > 0 ? info.elapsed_seconds / done_frac *
                                                 (static_cast<double>(options.epochs - first_epoch) - done_frac)
                                           : -1;
          progress(info);
        }
      }
      // Validation.
      EpochRecord rec;
      rec.train_loss = loss_sum / static_cast<double>(seen);
      rec.val_loss = j.current->Loss(j.val_in, j.val_tgt);
      if (strategy == CnnStrategy::kIndependent) {
        const Matrix p = DenormalizeOutputs(norm, data.val_past, j.current->Forward(j.val_in), residual, j.first_step);
        const Metrics m = ComputeMetrics(p, Cols(data.val_future, j.first_step, j.steps), j.steps);
        rec.val_mse = m.mse;
        rec.val_block_mse = {m.mse};
      } else {
        const Matrix p =
            PredictWith(strategy, alpha, horizon, norm, residual, {j.current.get()}, {0}, data.val_past, v_box);
        const Metrics m = ComputeMetrics(p, data.val_future, options.report_block);
        rec.val_mse = m.mse;
        rec.val_block_mse = m.block_mse;
      }
      rec.seconds = Now() - t_epoch;
      if (!std::isfinite(rec.val_mse)) rec.val_mse = std::numeric_limits<double>::infinity();
      if (rec.val_mse < j.best_val) {
        j.best_val = rec.val_mse;
        j.best_epoch = static_cast<int>(epoch);
        j.bad_epochs = 0;
        *j.best = *j.current;
      } else if (++j.bad_epochs >= options.patience) {
        j.stopped = true;
      }
      j.history.push_back({{"epoch", epoch}, {"train_loss", rec.train_loss}, {"val_loss", rec.val_loss},
                           {"val_mse", std::isfinite(rec.val_mse) ? Json(rec.val_mse) : Json(nullptr)},
                           {"val_block_mse", rec.val_block_mse}});
      last_val = rec.val_mse;
    }
    epochs_done = epoch;
    write_checkpoint(false);
    if (progress) {
      info.epoch_done = true;
      info.last_val_mse = last_val;
      info.elapsed_seconds = Now() - t_loop;
      const double per_epoch = info.elapsed_seconds / static_cast<double>(epoch - first_epoch);
      info.eta_seconds = per_epoch * static_cast<double>(options.epochs - epoch);
      progress(info);
    }
  }
  write_checkpoint(true);

  CnnTrainResult result;
  result.best.strategy = strategy;
  result.best.alpha = alpha;
  result.best.beta = beta;
  result.best.normalization = norm;
  result.best.residual = residual;
  for (auto& j : jobs) {
    result.best.first_step.push_back(j.first_step);
    result.best.nets.push_back(*j.best);
  }
  result.header = header;
  result.seconds = Now() - t_start;
  result.resumed = resumed;
  return result;
}

}  // namespace trajcast::train
