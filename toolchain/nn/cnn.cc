#include "toolchain/nn/cnn.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <utility>

#include "toolchain/nn/layers.h"
#include "toolchain/nn/limits.h"
#include "toolchain/nn/thread_pool.h"

// Construction, forward, backward and parameter views; the thread pool, layer kernels, Adam and
// checkpoints live in thread_pool.cc, layers.cc, adam.cc and checkpoint_io.cc.
namespace trajcast::nn {
namespace {

using detail::ApplyRelu;
using detail::Col2Im;
using detail::Im2Col;
using detail::Index;
using detail::kMaxLayers;
using detail::kMaxWidth;
using detail::MaskRelu;
using detail::MaxPool;
using detail::Product;
using detail::ThreadCount;
using ConstMap = Eigen::Map<const Matrix>;
using MutMap = Eigen::Map<Matrix>;
using ConstRow = Eigen::Map<const Eigen::RowVectorXf>;
using MutRow = Eigen::Map<Eigen::RowVectorXf>;

// Forward() without gradients works through large batches in chunks of this many windows, so
// the im2col buffers stay small (an evaluation may pass the whole test set at once).
constexpr Index kForwardChunk = 256;

}  // namespace

// ---- workspace ---------------------------------------------------------------------------------

struct Cnn::Workspace {
  Index batch = 0;
  std::vector<Matrix> acts;  // acts[i]: output of layer i; conv [B*T][out], dense [B][out]
  std::vector<Matrix> cols;  // im2col of conv layer i's input ([B*T][K*in]); empty for K == 1
  Matrix pooled;             // [B][C_last]
  Eigen::Matrix<int32_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> argmax;  // [B][C_last]
  Matrix d, d_prev, d_col;   // backward scratch
};

// ---- config and construction ------------------------------------------------------------------

const char* PoolName(Pool p) { return p == Pool::kFlatten ? "flatten" : "max"; }

Pool ParsePool(const std::string& name) {
  if (name == "max") return Pool::kMax;
  if (name == "flatten") return Pool::kFlatten;
  throw std::runtime_error("unknown pool '" + name + "' (max, flatten)");
}

void ValidateConfig(const CnnConfig& config) {
  if (config.pool != Pool::kMax && config.pool != Pool::kFlatten) throw std::runtime_error("cnn config: unknown pool");
  if (config.filters.empty() && config.pool == Pool::kMax) {
    throw std::runtime_error("cnn config: no conv filters (global max pool needs one; flatten does not)");
  }
  if (config.filters.size() + config.dense.size() + 1 > kMaxLayers) {
    throw std::runtime_error("cnn config: too many layers");
  }
  for (uint32_t f : config.filters) {
    if (f == 0 || f > kMaxWidth) {
      throw std::runtime_error("cnn config: conv filter count " + std::to_string(f) +
                               " out of range 1.." + std::to_string(kMaxWidth));
    }
  }
  for (uint32_t d : config.dense) {
    if (d == 0 || d > kMaxWidth) {
      throw std::runtime_error("cnn config: dense width " + std::to_string(d) +
                               " out of range 1.." + std::to_string(kMaxWidth));
    }
  }
  if (config.kernel == 0 || config.kernel > 1024) {
    throw std::runtime_error("cnn config: kernel " + std::to_string(config.kernel) +
                             " out of range 1..1024");
  }
  if (config.input_steps == 0 || config.input_steps > kMaxWidth) {
    throw std::runtime_error("cnn config: input_steps " + std::to_string(config.input_steps) +
                             " out of range");
  }
  if (config.input_channels != 2 && config.input_channels != 4) {
    throw std::runtime_error("cnn config: input_channels " + std::to_string(config.input_channels) +
                             " (2 = x, y or 4 = x, y, w, h)");
  }
  if (config.output_steps == 0 || config.output_steps > kMaxWidth / 2) {
    throw std::runtime_error("cnn config: output_steps " + std::to_string(config.output_steps) +
                             " out of range");
  }
  if (config.activation != Activation::kLinear && config.activation != Activation::kRelu) {
    throw std::runtime_error("cnn config: unknown activation");
  }
  if (config.pool == Pool::kFlatten) {
    const uint64_t channels = config.filters.empty() ? config.input_channels : config.filters.back();
    if (channels * config.input_steps > kMaxWidth) {
      throw std::runtime_error("cnn config: flatten width " + std::to_string(channels * config.input_steps) +
                               " (steps x channels) out of range 1.." + std::to_string(kMaxWidth));
    }
  }
}

Cnn::Cnn() : ws_(std::make_unique<Workspace>()) {}
Cnn::~Cnn() = default;
Cnn::Cnn(Cnn&& other) noexcept = default;
Cnn& Cnn::operator=(Cnn&& other) noexcept = default;

Cnn::Cnn(const Cnn& other)
    : config_(other.config_),
      layers_(other.layers_),
      params_(other.params_),
      grads_(other.grads_),
      adam_m_(other.adam_m_),
      adam_v_(other.adam_v_),
      adam_steps_(other.adam_steps_),
      threads_(other.threads_),
      ws_(std::make_unique<Workspace>()) {}

Cnn& Cnn::operator=(const Cnn& other) {
  if (this != &other) {
    Cnn copy(other);
    *this = std::move(copy);
  }
  return *this;
}

void Cnn::BuildLayers() {
  layers_.clear();
  size_t offset = 0;
  uint32_t channels = config_.input_channels;
  const bool relu = config_.activation == Activation::kRelu;
  auto add = [&](bool conv, uint32_t in, uint32_t out, uint32_t kernel, bool r) {
    Layer l;
    l.conv = conv;
    l.in = in;
    l.out = out;
    l.kernel = kernel;
    l.relu = r;
    l.weight_offset = offset;
    offset += static_cast<size_t>(out) * kernel * in;
    l.bias_offset = offset;
    offset += out;
    layers_.push_back(l);
  };
  for (uint32_t f : config_.filters) {
    add(true, channels, f, config_.kernel, relu);
    channels = f;
  }
  if (config_.pool == Pool::kFlatten) channels *= config_.input_steps;
  for (uint32_t d : config_.dense) {
    add(false, channels, d, 1, relu);
    channels = d;
  }
  add(false, channels, 2 * config_.output_steps, 1, false);
  params_.assign(offset, 0.0f);
  grads_.assign(offset, 0.0f);
  adam_m_.assign(offset, 0.0f);
  adam_v_.assign(offset, 0.0f);
}

Cnn::Cnn(const CnnConfig& config, uint64_t seed) : config_(config), ws_(std::make_unique<Workspace>()) {
  ValidateConfig(config_);
  BuildLayers();
  std::mt19937_64 rng(seed);
  // 24 random bits -> [0, 1): identical on every platform, unlike std::uniform_real_distribution.
  auto uniform = [&rng](float bound) {
    const float u = static_cast<float>(rng() >> 40) * (1.0f / 16777216.0f);
    return (2.0f * u - 1.0f) * bound;
  };
  for (const Layer& l : layers_) {
    const float bound = 1.0f / std::sqrt(static_cast<float>(l.in) * static_cast<float>(l.kernel));
    const size_t nw = static_cast<size_t>(l.out) * l.kernel * l.in;
    for (size_t i = 0; i < nw; ++i) params_[l.weight_offset + i] = uniform(bound);
    for (size_t i = 0; i < l.out; ++i) params_[l.bias_offset + i] = uniform(bound);
  }
}

void Cnn::set_num_threads(uint32_t threads) { threads_ = threads; }
uint32_t Cnn::num_threads() const { return static_cast<uint32_t>(ThreadCount(threads_)); }

// ---- forward ----------------------------------------------------------------------------------

const float* Cnn::DenseInput(const Matrix& inputs, const Workspace& ws) const {
  const size_t num_conv = config_.filters.size();
  if (config_.pool == Pool::kMax) return ws.pooled.data();
  // Flatten: [B*T][C] row-major is [B][T*C] row-major, the same floats in the same order.
  return num_conv == 0 ? inputs.data() : ws.acts[num_conv - 1].data();
}

void Cnn::ForwardInto(const Matrix& inputs, Workspace& ws) const {
  const Index batch = inputs.rows();
  const Index steps = config_.input_steps;
  const int threads = ThreadCount(threads_);
  const size_t num_conv = config_.filters.size();
  ws.batch = batch;
  ws.acts.resize(layers_.size());
  ws.cols.resize(num_conv);
  const float* p = params_.data();

  size_t i = 0;
  for (; i < num_conv; ++i) {
    const Layer& l = layers_[i];
    const Index in = l.in, out = l.out, k = l.kernel;
    const float* prev = i == 0 ? inputs.data() : ws.acts[i - 1].data();
    Matrix& y = ws.acts[i];
    y.resize(batch * steps, out);
    ConstMap w(p + l.weight_offset, out, k * in);
    if (k == 1) {
      Product(ConstMap(prev, batch * steps, in), w.transpose(), y, threads);
    } else {
      Matrix& col = ws.cols[i];
      col.resize(batch * steps, k * in);
      Im2Col(prev, batch, steps, in, k, col.data(), threads);
      Product(col, w.transpose(), y, threads);
    }
    y.rowwise() += ConstRow(p + l.bias_offset, out);
    if (l.relu) ApplyRelu(y);
  }

  if (config_.pool == Pool::kMax) {
    const Index channels = layers_[i - 1].out;
    ws.pooled.resize(batch, channels);
    ws.argmax.resize(batch, channels);
    MaxPool(ws.acts[i - 1].data(), batch, steps, channels, ws.pooled.data(), ws.argmax.data());
  }

  for (; i < layers_.size(); ++i) {
    const Layer& l = layers_[i];
    const ConstMap x(i == num_conv ? DenseInput(inputs, ws) : ws.acts[i - 1].data(), batch, l.in);
    Matrix& y = ws.acts[i];
    y.resize(batch, l.out);
    Product(x, ConstMap(p + l.weight_offset, l.out, l.in).transpose(), y, threads);
    y.rowwise() += ConstRow(p + l.bias_offset, l.out);
    if (l.relu) ApplyRelu(y);
  }
}

namespace {
void CheckWidth(const Matrix& m, uint32_t steps, const char* what, uint32_t channels = 2) {
  if (m.cols() != static_cast<Index>(channels) * steps) {
    throw std::runtime_error(std::string("cnn: ") + what + " have " + std::to_string(m.cols()) +
                             " columns, expected " + std::to_string(channels * steps));
  }
}
}  // namespace

Matrix Cnn::Forward(const Matrix& inputs) const {
  CheckWidth(inputs, config_.input_steps, "inputs", config_.input_channels);
  Matrix out(inputs.rows(), 2 * config_.output_steps);
  Workspace ws;
  Matrix chunk;
  for (Index r = 0; r < inputs.rows(); r += kForwardChunk) {
    const Index n = std::min(kForwardChunk, inputs.rows() - r);
    if (r == 0 && n == inputs.rows()) {
      ForwardInto(inputs, ws);
    } else {
      chunk = inputs.middleRows(r, n);
      ForwardInto(chunk, ws);
    }
    out.middleRows(r, n) = ws.acts.back();
  }
  return out;
}

double Cnn::Loss(const Matrix& inputs, const Matrix& targets, const LossSpec& loss) const {
  CheckWidth(targets, config_.output_steps, "targets");
  if (targets.rows() != inputs.rows() || inputs.rows() == 0) {
    throw std::runtime_error("cnn: " + std::to_string(inputs.rows()) + " input rows but " +
                             std::to_string(targets.rows()) + " target rows");
  }
  return detail::EvalLoss(Forward(inputs), targets, loss, nullptr);
}

// ---- backward ---------------------------------------------------------------------------------

void Cnn::Backward(const Matrix& inputs, Workspace& ws) {
  const Index batch = ws.batch;
  const Index steps = config_.input_steps;
  const int threads = ThreadCount(threads_);
  const float* p = params_.data();
  float* g = grads_.data();
  const size_t num_conv = config_.filters.size();

  // ws.d holds d(loss)/d(output of layer i) on entry to each iteration.
  for (size_t i = layers_.size(); i-- > num_conv;) {
    const Layer& l = layers_[i];
    if (l.relu) MaskRelu(ws.d, ws.acts[i]);
    const ConstMap x(i == num_conv ? DenseInput(inputs, ws) : ws.acts[i - 1].data(), batch, l.in);
    Product(ws.d.transpose(), x, MutMap(g + l.weight_offset, l.out, l.in), threads);
    MutRow(g + l.bias_offset, l.out) = ws.d.colwise().sum();
    if (i == 0) return;  // an MLP: no gradient for the inputs
    ws.d_prev.resize(batch, l.in);
    Product(ws.d, ConstMap(p + l.weight_offset, l.out, l.in), ws.d_prev, threads);
    std::swap(ws.d, ws.d_prev);
  }

  const Index channels = layers_[num_conv - 1].out;
  if (config_.pool == Pool::kMax) {
    // The gradient goes to the first maximum of each channel.
    ws.d_prev.setZero(batch * steps, channels);
    for (Index b = 0; b < batch; ++b) {
      for (Index c = 0; c < channels; ++c) {
        ws.d_prev(b * steps + ws.argmax(b, c), c) = ws.d(b, c);
      }
    }
  } else {
    ws.d_prev = ConstMap(ws.d.data(), batch * steps, channels);  // [B][T*C] -> [B*T][C]
  }
  std::swap(ws.d, ws.d_prev);

  for (size_t i = num_conv; i-- > 0;) {
    const Layer& l = layers_[i];
    const Index in = l.in, out = l.out, k = l.kernel;
    if (l.relu) MaskRelu(ws.d, ws.acts[i]);
    MutMap gw(g + l.weight_offset, out, k * in);
    if (k == 1) {
      const float* prev = i == 0 ? inputs.data() : ws.acts[i - 1].data();
      Product(ws.d.transpose(), ConstMap(prev, batch * steps, in), gw, threads);
    } else {
      Product(ws.d.transpose(), ws.cols[i], gw, threads);
    }
    MutRow(g + l.bias_offset, out) = ws.d.colwise().sum();
    if (i == 0) break;  // no gradient for the inputs
    ConstMap w(p + l.weight_offset, out, k * in);
    ws.d_prev.resize(batch * steps, in);
    if (k == 1) {
      Product(ws.d, w, ws.d_prev, threads);
    } else {
      ws.d_col.resize(batch * steps, k * in);
      Product(ws.d, w, ws.d_col, threads);
      Col2Im(ws.d_col.data(), batch, steps, in, k, ws.d_prev.data(), threads);
    }
    std::swap(ws.d, ws.d_prev);
  }
}

double Cnn::LossAndGradients(const Matrix& inputs, const Matrix& targets, const LossSpec& loss_spec) {
  CheckWidth(inputs, config_.input_steps, "inputs", config_.input_channels);
  CheckWidth(targets, config_.output_steps, "targets");
  if (targets.rows() != inputs.rows() || inputs.rows() == 0) {
    throw std::runtime_error("cnn: " + std::to_string(inputs.rows()) + " input rows but " +
                             std::to_string(targets.rows()) + " target rows");
  }
  Workspace& ws = *ws_;
  ForwardInto(inputs, ws);
  const double loss = detail::EvalLoss(ws.acts.back(), targets, loss_spec, &ws.d);
  Backward(inputs, ws);
  return loss;
}

// ---- parameters -------------------------------------------------------------------------------

namespace {
std::string LayerName(size_t i, size_t num_conv, size_t num_layers) {
  if (i < num_conv) return "conv" + std::to_string(i);
  if (i + 1 == num_layers) return "head";
  return "dense" + std::to_string(i - num_conv);
}
}  // namespace

std::vector<ParamView> Cnn::Parameters() {
  std::vector<ParamView> views;
  for (size_t i = 0; i < layers_.size(); ++i) {
    const Layer& l = layers_[i];
    const std::string name = LayerName(i, config_.filters.size(), layers_.size());
    views.push_back({name + ".weight", params_.data() + l.weight_offset,
                     static_cast<size_t>(l.out) * l.kernel * l.in});
    views.push_back({name + ".bias", params_.data() + l.bias_offset, l.out});
  }
  return views;
}

std::vector<ParamView> Cnn::Gradients() {
  std::vector<ParamView> views = Parameters();
  for (ParamView& v : views) v.data = grads_.data() + (v.data - params_.data());
  return views;
}

formats::NetworkSpec Cnn::ToNetworkSpec(uint32_t first_step) const {
  formats::NetworkSpec spec;
  spec.first_step = first_step;
  spec.output_steps = config_.output_steps;
  const formats::LayerKind pool =
      config_.pool == Pool::kFlatten ? formats::LayerKind::kFlatten : formats::LayerKind::kGlobalMaxPool1D;
  spec.layers = formats::CnnLayerShapes(config_.filters, config_.kernel, config_.dense, config_.output_steps,
                                        config_.activation, config_.input_channels, pool, config_.input_steps);
  size_t li = 0;
  for (formats::LayerSpec& s : spec.layers) {
    if (s.kind == pool) continue;  // no parameters
    if (li >= layers_.size()) throw std::logic_error("cnn: layer list disagrees with formats");
    const Layer& l = layers_[li++];
    const uint32_t kernel = s.kind == formats::LayerKind::kConv1D ? s.kernel_size : 1;
    if (s.in != l.in || s.out != l.out || kernel != l.kernel ||
        (s.kind == formats::LayerKind::kConv1D) != l.conv) {
      throw std::logic_error("cnn: layer shapes disagree with formats::CnnLayerShapes");
    }
    const auto* w = params_.data() + l.weight_offset;
    s.weights.assign(w, w + static_cast<size_t>(l.out) * l.kernel * l.in);
    const auto* b = params_.data() + l.bias_offset;
    s.bias.assign(b, b + l.out);
  }
  if (li != layers_.size()) throw std::logic_error("cnn: layer list disagrees with formats");
  return spec;
}

}  // namespace trajcast::nn
