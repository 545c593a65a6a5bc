// The checkpoint container of cnn_model.h (format below) and the JSON of its header's network
// configurations and normalisation.
#include <algorithm>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "formats/atomic_file.h"
#include "toolchain/train/cnn_model.h"

namespace trajcast::train {
namespace {

using Json = nlohmann::json;

constexpr char kMagic[4] = {'T', 'C', 'C', 'K'};
// Version 2 stores each best network's parameters only (no Adam moments; none when they equal
// the current network's) and no current network for one that has stopped; version 1 stored
// both sets in full. Both are read.
constexpr uint32_t kCheckpointVersion = 2;

}  // namespace

Json CnnConfigToJson(const nn::CnnConfig& c) {
  return {{"filters", c.filters},
          {"kernel", c.kernel},
          {"dense", c.dense},
          {"input_steps", c.input_steps},
          {"input_channels", c.input_channels},
          {"output_steps", c.output_steps},
          {"activation", formats::ActivationName(c.activation)},
          {"pool", nn::PoolName(c.pool)}};
}

nn::CnnConfig CnnConfigFromJson(const Json& j) {
  nn::CnnConfig c;
  c.filters = j.at("filters").get<std::vector<uint32_t>>();
  c.kernel = j.at("kernel");
  c.dense = j.at("dense").get<std::vector<uint32_t>>();
  c.input_steps = j.at("input_steps");
  c.input_channels = j.value("input_channels", 2u);  // absent from checkpoints of (x, y) networks
  c.output_steps = j.at("output_steps");
  c.activation = formats::ParseActivation(j.at("activation").get<std::string>());
  c.pool = nn::ParsePool(j.value("pool", std::string("max")));  // absent before --pool: max
  return c;
}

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
      raw->best.push_back(WithParameters(CnnConfigFromJson(nets[i].at("config")), params));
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
  SaveCheckpoint(path, ckpt.header, best, current);
}

void SaveCheckpoint(const std::string& path, const Json& header, const std::vector<const nn::Cnn*>& best,
                    const std::vector<const nn::Cnn*>& current) {
  formats::WriteFileAtomically(path, Serialize(header, best, current));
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

}  // namespace trajcast::train
