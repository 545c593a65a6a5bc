#include "toolchain/nn/cnn.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <functional>
#include <istream>
#include <mutex>
#include <ostream>
#include <random>
#include <stdexcept>
#include <thread>
#include <utility>

namespace trajcast::nn {
namespace {

using ConstMap = Eigen::Map<const Matrix>;
using MutMap = Eigen::Map<Matrix>;
using ConstRow = Eigen::Map<const Eigen::RowVectorXf>;
using MutRow = Eigen::Map<Eigen::RowVectorXf>;
using Index = Eigen::Index;

// Forward() without gradients works through large batches in chunks of this many windows, so
// the im2col buffers stay small (an evaluation may pass the whole test set at once).
constexpr Index kForwardChunk = 256;

// Sanity limits for Load, so a corrupt header cannot ask for absurd allocations.
constexpr uint32_t kMaxLayers = 256;
constexpr uint32_t kMaxWidth = 1u << 16;
constexpr uint32_t kMagic = 0x4E4E4354;  // "TCNN" little-endian
constexpr uint32_t kVersion = 1;
constexpr uint64_t kMaxParameters = 1ull << 31;

// Parameters of a valid config, in 64 bits (a corrupt header must not overflow it).
uint64_t ParameterCount(const CnnConfig& c) {
  uint64_t total = 0, channels = 2;
  for (uint32_t f : c.filters) {
    total += f * (channels * c.kernel + 1);
    channels = f;
  }
  for (uint32_t d : c.dense) {
    total += d * (channels + 1);
    channels = d;
  }
  return total + 2ull * c.output_steps * (channels + 1);
}

// ---- threads --------------------------------------------------------------------------------
//
// A small pool (hardware_concurrency - 1 workers, made on first use) that runs `chunks` pieces of
// work on the caller and the workers, handing out chunks dynamically. Waits spin briefly, then
// sleep. Not OpenMP or Eigen's parallel GEMM: Eigen busy-waits between its threads, and OpenMP
// spins by default, and both then collapse to a fraction of serial speed when other processes
// take a core (measured on the shared 2-core build machine: 4-8x slower than one thread). Here a
// worker that is not scheduled simply gets fewer chunks.
class ThreadPool {
 public:
  static ThreadPool& Get() {
    static ThreadPool pool;
    return pool;
  }

  // Runs f(c) for every c in [0, chunks) on at most `threads` threads; returns when all are done.
  void Run(int threads, int chunks, const std::function<void(int)>& f) {
    std::unique_lock<std::mutex> exclusive(run_mutex_, std::try_to_lock);
    if (threads <= 1 || chunks <= 1 || chunks > 0xffff || workers_.empty() ||
        !exclusive.owns_lock()) {
      for (int c = 0; c < chunks; ++c) f(c);  // also when another Cnn is using the pool
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      task_ = &f;
      helpers_ = std::min<int>(threads - 1, static_cast<int>(workers_.size()));
      done_.store(0, std::memory_order_relaxed);
      ++generation_;
      next_.store(generation_ << 32 | static_cast<uint64_t>(chunks) << 16,
                  std::memory_order_release);
      published_.store(generation_, std::memory_order_release);
    }
    wake_.notify_all();
    Drain(generation_);
    for (int spin = 0; done_.load(std::memory_order_acquire) < chunks; ++spin) {
      if (spin < kSpins) {
        Pause();
        continue;
      }
      std::unique_lock<std::mutex> lock(mutex_);
      finished_.wait(lock, [&] { return done_.load(std::memory_order_acquire) >= chunks; });
    }
  }

 private:
  static constexpr int kSpins = 4000;  // ~50 us of pause instructions before sleeping

  ThreadPool() {
    const unsigned hw = std::thread::hardware_concurrency();
    for (unsigned i = 1; i < hw; ++i) workers_.emplace_back([this, i] { Work(static_cast<int>(i)); });
  }
  ~ThreadPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : workers_) t.join();
  }

  static void Pause() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }

  // Takes chunks of generation `gen` until none are left. The generation and the chunk count
  // are packed with the next chunk index into one word, so a worker still looking at an older
  // generation can never take a chunk of a later Run: its compare-exchange fails.
  void Drain(uint64_t gen) {
    for (;;) {
      uint64_t v = next_.load(std::memory_order_acquire);
      const auto index = static_cast<int>(v & 0xffff);
      const auto chunks = static_cast<int>((v >> 16) & 0xffff);
      if ((v >> 32) != gen || index >= chunks) return;
      if (!next_.compare_exchange_weak(v, v + 1, std::memory_order_acq_rel)) continue;
      (*task_)(index);
      if (done_.fetch_add(1, std::memory_order_acq_rel) + 1 == chunks) {
        std::lock_guard<std::mutex> lock(mutex_);
        finished_.notify_all();
      }
    }
  }

  void Work(int index) {
    uint64_t seen = 0;
    for (;;) {
      uint64_t gen = published_.load(std::memory_order_acquire);
      for (int spin = 0; gen == seen && spin < kSpins; ++spin) {
        Pause();
        gen = published_.load(std::memory_order_acquire);
      }
      if (gen == seen) {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || published_.load() != seen; });
        if (stop_) return;
        gen = published_.load();
      }
      seen = gen;
      int helpers = 0;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (generation_ != gen) continue;  // already superseded
        helpers = helpers_;
      }
      if (index <= helpers) Drain(gen);
    }
  }

  std::mutex run_mutex_;  // one Run at a time
  std::mutex mutex_;
  std::condition_variable wake_, finished_;
  std::vector<std::thread> workers_;
  const std::function<void(int)>* task_ = nullptr;
  int helpers_ = 0;
  uint64_t generation_ = 0;              // guarded by mutex_
  std::atomic<uint64_t> published_{0};   // generation_, readable without the lock
  std::atomic<uint64_t> next_{0};        // generation << 32 | chunks << 16 | next chunk
  std::atomic<int> done_{0};
  bool stop_ = false;
};

// Calls f(begin, end) over [0, n) split in pieces of `align` elements, on up to `threads`.
template <typename F>
void ParallelRange(Index n, Index align, int threads, F&& f) {
  const Index pieces = (n + align - 1) / align;
  const int chunks = static_cast<int>(std::min<Index>(pieces, 2 * static_cast<Index>(threads)));
  if (threads <= 1 || chunks <= 1) {
    f(Index{0}, n);
    return;
  }
  const Index per = (pieces + chunks - 1) / chunks * align;
  const std::function<void(int)> task = [&](int c) {
    const Index begin = std::min(n, c * per);
    const Index end = std::min(n, begin + per);
    if (end > begin) f(begin, end);
  };
  ThreadPool::Get().Run(threads, chunks, task);
}

// Products below this many multiply-adds run on one thread: handing out work would cost more.
constexpr double kParallelMacs = 1 << 20;

// out = lhs * rhs, the columns of out (and rhs) split into slabs of whole 16-float vectors, each a
// serial Eigen GEMM.
template <typename Lhs, typename Rhs, typename Out>
void Product(const Lhs& lhs, const Rhs& rhs, Out&& out, int threads) {
  const Index n = out.cols();
  const double macs = static_cast<double>(lhs.rows()) * static_cast<double>(lhs.cols()) *
                      static_cast<double>(n);
  if (threads <= 1 || macs < kParallelMacs || n < 64) {
    out.noalias() = lhs * rhs;
    return;
  }
  ParallelRange(n, 16, threads, [&](Index begin, Index end) {
    out.middleCols(begin, end - begin).noalias() = lhs * rhs.middleCols(begin, end - begin);
  });
}

int ThreadCount(uint32_t requested) {
  if (requested != 0) return static_cast<int>(requested);
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

// col[b*T + t][k*C + c] = a[b*T + t + k - pad][c], zero outside the sequence.
void Im2Col(const float* a, Index batch, Index steps, Index channels, Index kernel, float* col,
            int threads) {
  const Index pad = (kernel - 1) / 2;
  const Index width = kernel * channels;
  const size_t bytes = static_cast<size_t>(channels) * sizeof(float);
  const int t = batch * steps * width > (1 << 18) ? threads : 1;
  ParallelRange(batch * steps, 8, t, [&](Index begin, Index end) {
    for (Index r = begin; r < end; ++r) {
      const Index b = r / steps, s = r % steps;
      float* row = col + r * width;
      for (Index k = 0; k < kernel; ++k) {
        const Index src = s + k - pad;
        if (src < 0 || src >= steps) {
          std::memset(row + k * channels, 0, bytes);
        } else {
          std::memcpy(row + k * channels, a + (b * steps + src) * channels, bytes);
        }
      }
    }
  });
}

// The adjoint of Im2Col: da[b*T + s][c] = sum over (t, k) with t + k - pad = s of dcol[..].
void Col2Im(const float* dcol, Index batch, Index steps, Index channels, Index kernel, float* da,
            int threads) {
  const Index pad = (kernel - 1) / 2;
  const Index width = kernel * channels;
  const int t = batch * steps * width > (1 << 18) ? threads : 1;
  ParallelRange(batch * steps, 8, t, [&](Index begin, Index end) {
    for (Index r = begin; r < end; ++r) {
      const Index b = r / steps, s = r % steps;
      float* out = da + r * channels;
      std::memset(out, 0, static_cast<size_t>(channels) * sizeof(float));
      for (Index k = 0; k < kernel; ++k) {
        const Index src = s - k + pad;
        if (src < 0 || src >= steps) continue;
        const float* in = dcol + (b * steps + src) * width + k * channels;
        for (Index c = 0; c < channels; ++c) out[c] += in[c];
      }
    }
  });
}

// Keeps the first maximum over time per channel, as the runtime does.
void MaxPool(const float* a, Index batch, Index steps, Index channels, float* pooled,
             int32_t* argmax) {
  for (Index b = 0; b < batch; ++b) {
    float* best = pooled + b * channels;
    int32_t* idx = argmax + b * channels;
    const float* first = a + b * steps * channels;
    std::memcpy(best, first, static_cast<size_t>(channels) * sizeof(float));
    std::fill(idx, idx + channels, 0);
    for (Index t = 1; t < steps; ++t) {
      const float* row = first + t * channels;
      for (Index c = 0; c < channels; ++c) {
        if (row[c] > best[c]) {
          best[c] = row[c];
          idx[c] = static_cast<int32_t>(t);
        }
      }
    }
  }
}

void ApplyRelu(Matrix& m) { m = m.cwiseMax(0.0f); }

// d *= (activation > 0): the ReLU gradient, taken from the layer's output.
void MaskRelu(Matrix& d, const Matrix& activation) {
  d.array() *= (activation.array() > 0.0f).cast<float>();
}

// ---- binary I/O ------------------------------------------------------------------------------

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
  void Floats(const std::vector<float>& v) { Bytes(v.data(), v.size() * sizeof(float)); }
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
  void Floats(std::vector<float>& v) { Bytes(v.data(), v.size() * sizeof(float)); }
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

void ValidateConfig(const CnnConfig& config) {
  if (config.filters.empty()) throw std::runtime_error("cnn config: no conv filters");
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
  if (config.output_steps == 0 || config.output_steps > kMaxWidth / 2) {
    throw std::runtime_error("cnn config: output_steps " + std::to_string(config.output_steps) +
                             " out of range");
  }
  if (config.activation != Activation::kLinear && config.activation != Activation::kRelu) {
    throw std::runtime_error("cnn config: unknown activation");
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
  uint32_t channels = 2;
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

void Cnn::ForwardInto(const Matrix& inputs, Workspace& ws) const {
  const Index batch = inputs.rows();
  const Index steps = config_.input_steps;
  const int threads = ThreadCount(threads_);
  ws.batch = batch;
  ws.acts.resize(layers_.size());
  ws.cols.resize(config_.filters.size());
  const float* p = params_.data();

  size_t i = 0;
  for (; i < config_.filters.size(); ++i) {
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

  const Index channels = layers_[i - 1].out;
  ws.pooled.resize(batch, channels);
  ws.argmax.resize(batch, channels);
  MaxPool(ws.acts[i - 1].data(), batch, steps, channels, ws.pooled.data(), ws.argmax.data());

  for (; i < layers_.size(); ++i) {
    const Layer& l = layers_[i];
    const Matrix& x = i == config_.filters.size() ? ws.pooled : ws.acts[i - 1];
    Matrix& y = ws.acts[i];
    y.resize(batch, l.out);
    Product(x, ConstMap(p + l.weight_offset, l.out, l.in).transpose(), y, threads);
    y.rowwise() += ConstRow(p + l.bias_offset, l.out);
    if (l.relu) ApplyRelu(y);
  }
}

namespace {
void CheckWidth(const Matrix& m, uint32_t steps, const char* what) {
  if (m.cols() != static_cast<Index>(2) * steps) {
    throw std::runtime_error(std::string("cnn: ") + what + " have " + std::to_string(m.cols()) +
                             " columns, expected " + std::to_string(2 * steps));
  }
}
}  // namespace

Matrix Cnn::Forward(const Matrix& inputs) const {
  CheckWidth(inputs, config_.input_steps, "inputs");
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

double Cnn::Loss(const Matrix& inputs, const Matrix& targets) const {
  CheckWidth(targets, config_.output_steps, "targets");
  if (targets.rows() != inputs.rows() || inputs.rows() == 0) {
    throw std::runtime_error("cnn: " + std::to_string(inputs.rows()) + " input rows but " +
                             std::to_string(targets.rows()) + " target rows");
  }
  const Matrix y = Forward(inputs);
  return (y - targets).cast<double>().squaredNorm() / static_cast<double>(y.size());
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
    const Matrix& x = i == num_conv ? ws.pooled : ws.acts[i - 1];
    Product(ws.d.transpose(), x, MutMap(g + l.weight_offset, l.out, l.in), threads);
    MutRow(g + l.bias_offset, l.out) = ws.d.colwise().sum();
    ws.d_prev.resize(batch, l.in);
    Product(ws.d, ConstMap(p + l.weight_offset, l.out, l.in), ws.d_prev, threads);
    std::swap(ws.d, ws.d_prev);
  }

  // Max pool: the gradient goes to the first maximum of each channel.
  const Index channels = layers_[num_conv - 1].out;
  ws.d_prev.setZero(batch * steps, channels);
  for (Index b = 0; b < batch; ++b) {
    for (Index c = 0; c < channels; ++c) {
      ws.d_prev(b * steps + ws.argmax(b, c), c) = ws.d(b, c);
    }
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

double Cnn::LossAndGradients(const Matrix& inputs, const Matrix& targets) {
  CheckWidth(inputs, config_.input_steps, "inputs");
  CheckWidth(targets, config_.output_steps, "targets");
  if (targets.rows() != inputs.rows() || inputs.rows() == 0) {
    throw std::runtime_error("cnn: " + std::to_string(inputs.rows()) + " input rows but " +
                             std::to_string(targets.rows()) + " target rows");
  }
  Workspace& ws = *ws_;
  ForwardInto(inputs, ws);
  const Matrix& y = ws.acts.back();
  ws.d.resize(y.rows(), y.cols());
  ws.d = y - targets;
  const double loss = ws.d.cast<double>().squaredNorm() / static_cast<double>(y.size());
  ws.d *= 2.0f / static_cast<float>(y.size());
  Backward(inputs, ws);
  return loss;
}

// ---- Adam ---------------------------------------------------------------------------------------

void Cnn::AdamUpdate(const AdamOptions& adam) {
  ++adam_steps_;
  const double t = static_cast<double>(adam_steps_);
  const float step_size = static_cast<float>(adam.lr / (1.0 - std::pow(double{adam.beta1}, t)));
  const float bc2_sqrt = static_cast<float>(std::sqrt(1.0 - std::pow(double{adam.beta2}, t)));
  const float b1 = adam.beta1, b2 = adam.beta2, eps = adam.eps;
  const float c1 = 1.0f - b1, c2 = 1.0f - b2;
  const auto n = static_cast<Index>(params_.size());
  const int threads = n > (1 << 16) ? ThreadCount(threads_) : 1;
  // Eigen arrays, so the update vectorises (sqrt and division included).
  ParallelRange(n, 4096, threads, [&](Index begin, Index end) {
    using Arr = Eigen::Map<Eigen::ArrayXf>;
    const Index len = end - begin;
    Arr p(params_.data() + begin, len), m(adam_m_.data() + begin, len);
    Arr v(adam_v_.data() + begin, len);
    const Eigen::Map<const Eigen::ArrayXf> g(grads_.data() + begin, len);
    m = b1 * m + c1 * g;
    v = b2 * v + c2 * g.square();
    p -= step_size * m / (v.sqrt() / bc2_sqrt + eps);
  });
}

float Cnn::TrainStep(const Matrix& inputs, const Matrix& targets, const AdamOptions& adam) {
  const double loss = LossAndGradients(inputs, targets);
  AdamUpdate(adam);
  return static_cast<float>(loss);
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
  spec.layers = formats::CnnLayerShapes(config_.filters, config_.kernel, config_.dense,
                                        config_.output_steps,
                                        config_.activation);
  size_t li = 0;
  for (formats::LayerSpec& s : spec.layers) {
    if (s.kind == formats::LayerKind::kGlobalMaxPool1D) continue;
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
  w.Pod<uint32_t>(config_.output_steps);
  w.Pod<uint32_t>(config_.activation == Activation::kRelu ? 1u : 0u);
  w.Pod<uint64_t>(adam_steps_);
  w.Pod<uint64_t>(params_.size());
  w.Floats(params_);
  w.Floats(adam_m_);
  w.Floats(adam_v_);
  w.Finish();
}

Cnn Cnn::Load(std::istream& in) {
  Reader r(in);
  if (r.Pod<uint32_t>() != kMagic) throw std::runtime_error("cnn checkpoint: not a TCNN stream");
  const auto version = r.Pod<uint32_t>();
  if (version != kVersion) {
    throw std::runtime_error("cnn checkpoint: unknown version " + std::to_string(version));
  }
  Cnn cnn;
  const auto num_filters = r.Pod<uint32_t>();
  if (num_filters == 0 || num_filters > kMaxLayers) {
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
  cnn.config_.output_steps = r.Width("output_steps");
  const auto activation = r.Pod<uint32_t>();
  if (activation > 1) throw std::runtime_error("cnn checkpoint: corrupt activation");
  cnn.config_.activation = activation == 1 ? Activation::kRelu : Activation::kLinear;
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
  r.Floats(cnn.params_);
  r.Floats(cnn.adam_m_);
  r.Floats(cnn.adam_v_);
  r.CheckHash();
  return cnn;
}

}  // namespace trajcast::nn
