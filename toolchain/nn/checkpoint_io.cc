#include <cstdint>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>

#include "toolchain/nn/cnn.h"
#include "toolchain/nn/limits.h"

// Cnn::Save and Cnn::Load: the versioned binary checkpoint stream.
namespace trajcast::nn {
namespace {

using detail::kMaxLayers;
using detail::kMaxWidth;

constexpr uint32_t kMagic = 0x4E4E4354;  // "TCNN" little-endian
// Version 2 adds input_channels after input_steps, version 3 the pool after the activation (and
// allows no filters, with flatten); version 1 (always 2 channels) and 2 streams read as max pool.
constexpr uint32_t kVersion = 3;
constexpr uint64_t kMaxParameters = 1ull << 31;

// Parameters of a valid config, in 64 bits (a corrupt header must not overflow it).
uint64_t ParameterCount(const CnnConfig& c) {
  uint64_t total = 0, channels = c.input_channels;
  for (uint32_t f : c.filters) {
    total += f * (channels * c.kernel + 1);
    channels = f;
  }
  if (c.pool == Pool::kFlatten) channels *= c.input_steps;
  for (uint32_t d : c.dense) {
    total += d * (channels + 1);
    channels = d;
  }
  return total + 2ull * c.output_steps * (channels + 1);
}

class Fnv1a {
 public:
  void Add(const void* data, size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < size; ++i) {
      hash_ ^= p[i];
      hash_ *= 0x100000001b3ULL;
    }
  }
  uint64_t value() const { return hash_; }

 private:
  uint64_t hash_ = 0xcbf29ce484222325ULL;
};

class Writer {
 public:
  explicit Writer(std::ostream& out) : out_(out) {}
  void Bytes(const void* data, size_t size) {
    out_.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
    hash_.Add(data, size);
  }
  template <typename T>
  void Pod(T v) {
    Bytes(&v, sizeof v);
  }
  void Floats(const float* v, size_t n) { Bytes(v, n * sizeof(float)); }
  void Finish() {
    const uint64_t h = hash_.value();
    out_.write(reinterpret_cast<const char*>(&h), sizeof h);
    if (!out_) throw std::runtime_error("cnn checkpoint: write failed");
  }

 private:
  std::ostream& out_;
  Fnv1a hash_;
};

class Reader {
 public:
  explicit Reader(std::istream& in) : in_(in) {}
  void Bytes(void* data, size_t size) {
    in_.read(static_cast<char*>(data), static_cast<std::streamsize>(size));
    if (static_cast<size_t>(in_.gcount()) != size) {
      throw std::runtime_error("cnn checkpoint: truncated stream");
    }
    hash_.Add(data, size);
  }
  template <typename T>
  T Pod() {
    T v{};
    Bytes(&v, sizeof v);
    return v;
  }
  uint32_t Width(const char* what) {
    const auto v = Pod<uint32_t>();
    if (v == 0 || v > kMaxWidth) {
      throw std::runtime_error(std::string("cnn checkpoint: corrupt ") + what + " " +
                               std::to_string(v));
    }
    return v;
  }
  void Floats(float* v, size_t n) { Bytes(v, n * sizeof(float)); }
  void CheckHash() {
    const uint64_t expected = hash_.value();
    uint64_t stored = 0;
    in_.read(reinterpret_cast<char*>(&stored), sizeof stored);
    if (static_cast<size_t>(in_.gcount()) != sizeof stored) {
      throw std::runtime_error("cnn checkpoint: truncated stream");
    }
    if (stored != expected) throw std::runtime_error("cnn checkpoint: checksum mismatch");
  }

 private:
  std::istream& in_;
  Fnv1a hash_;
};

}  // namespace

// ---- checkpoints ------------------------------------------------------------------------------

void Cnn::Save(std::ostream& out) const {
  Writer w(out);
  w.Pod<uint32_t>(kMagic);
  w.Pod<uint32_t>(kVersion);
  w.Pod<uint32_t>(static_cast<uint32_t>(config_.filters.size()));
  for (uint32_t f : config_.filters) w.Pod<uint32_t>(f);
  w.Pod<uint32_t>(config_.kernel);
  w.Pod<uint32_t>(static_cast<uint32_t>(config_.dense.size()));
  for (uint32_t d : config_.dense) w.Pod<uint32_t>(d);
  w.Pod<uint32_t>(config_.input_steps);
  w.Pod<uint32_t>(config_.input_channels);
  w.Pod<uint32_t>(config_.output_steps);
  w.Pod<uint32_t>(config_.activation == Activation::kRelu ? 1u : 0u);
  w.Pod<uint32_t>(static_cast<uint32_t>(config_.pool));
  w.Pod<uint64_t>(adam_steps_);
  w.Pod<uint64_t>(params_.size());
  w.Floats(params_.data(), params_.size());
  w.Floats(adam_m_.data(), adam_m_.size());
  w.Floats(adam_v_.data(), adam_v_.size());
  w.Finish();
}

Cnn Cnn::Load(std::istream& in) {
  Reader r(in);
  if (r.Pod<uint32_t>() != kMagic) throw std::runtime_error("cnn checkpoint: not a TCNN stream");
  const auto version = r.Pod<uint32_t>();
  if (version == 0 || version > kVersion) {
    throw std::runtime_error("cnn checkpoint: unknown version " + std::to_string(version));
  }
  Cnn cnn;
  const auto num_filters = r.Pod<uint32_t>();
  if ((num_filters == 0 && version < 3) || num_filters > kMaxLayers) {
    throw std::runtime_error("cnn checkpoint: corrupt filter count");
  }
  cnn.config_.filters.resize(num_filters);
  for (uint32_t& f : cnn.config_.filters) f = r.Width("filter count");
  cnn.config_.kernel = r.Width("kernel");
  const auto num_dense = r.Pod<uint32_t>();
  if (num_dense > kMaxLayers) throw std::runtime_error("cnn checkpoint: corrupt dense count");
  cnn.config_.dense.resize(num_dense);
  for (uint32_t& d : cnn.config_.dense) d = r.Width("dense width");
  cnn.config_.input_steps = r.Width("input_steps");
  cnn.config_.input_channels = version >= 2 ? r.Pod<uint32_t>() : 2;
  cnn.config_.output_steps = r.Width("output_steps");
  const auto activation = r.Pod<uint32_t>();
  if (activation > 1) throw std::runtime_error("cnn checkpoint: corrupt activation");
  cnn.config_.activation = activation == 1 ? Activation::kRelu : Activation::kLinear;
  const auto pool = version >= 3 ? r.Pod<uint32_t>() : 0u;
  if (pool > 1) throw std::runtime_error("cnn checkpoint: corrupt pool");
  cnn.config_.pool = pool == 1 ? Pool::kFlatten : Pool::kMax;
  try {
    ValidateConfig(cnn.config_);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("cnn checkpoint: corrupt config: ") + e.what());
  }
  cnn.adam_steps_ = r.Pod<uint64_t>();
  const auto count = r.Pod<uint64_t>();
  if (count != ParameterCount(cnn.config_)) {
    throw std::runtime_error("cnn checkpoint: parameter count " + std::to_string(count) +
                             " does not match the config (" +
                             std::to_string(ParameterCount(cnn.config_)) + ")");
  }
  if (count > kMaxParameters) throw std::runtime_error("cnn checkpoint: model too large");
  cnn.BuildLayers();
  r.Floats(cnn.params_.data(), cnn.params_.size());
  r.Floats(cnn.adam_m_.data(), cnn.adam_m_.size());
  r.Floats(cnn.adam_v_.data(), cnn.adam_v_.size());
  r.CheckHash();
  return cnn;
}

}  // namespace trajcast::nn
