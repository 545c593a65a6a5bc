// The paper's 1-D CNN on Eigen: forward, backward (MSE or ADE loss), Adam, checkpoints, export
// layout.
//
//   input [input_steps][input_channels] -> Conv1D(filters[0]) -> ... -> Conv1D(filters.back())
//         -> pool -> Dense(dense[0]) -> ... -> Dense(dense.back())
//         -> Dense head (2 * output_steps, always linear) -> output [output_steps][2]
//
// pool: Pool::kMax = GlobalMaxPool1D over time ([T][C] -> [C], the paper's), or Pool::kFlatten =
// the last conv layer's [T][C] as one vector of T*C, row-major, time-major (the runtime's layout,
// schema 1.6 Flatten); with kFlatten `filters` may be empty, and the dense layers then see the
// normalised input window (x0, y0, x1, y1, ...): an MLP.
//
// Conv1D: stride 1, zero 'same' padding with pad_left = (kernel - 1) / 2 (as PyTorch
// padding='same' and the runtime), any kernel >= 1, also longer than the sequence.
// GlobalMaxPool1D: per channel, the maximum over time; its gradient goes to the first maximum
// (the same tie rule as the runtime).
//
// Flatten: Dense(in = T*C) after it, its weight [out][T*C] indexed by t*C + c.
//
// Parameter layouts are the model file's (schemas/trajcast_model.fbs), so ToNetworkSpec copies:
//   conv<i>.weight [out][kernel][in], conv<i>.bias [out]
//   dense<i>.weight [out][in],        dense<i>.bias [out]   (i counts the hidden layers)
//   head.weight [2*output_steps][dense.back()], head.bias [2*output_steps]
// All parameters live in one contiguous float buffer (same for gradients and Adam moments);
// ParamView pointers stay valid until the Cnn is moved, assigned or destroyed.
//
// Threads: the large products (one GEMM per layer for the whole batch, conv as im2col), im2col
// and Adam are split over up to num_threads() threads of an internal pool (default: the
// machine's cores; the pool is shared, and a second Cnn using it at the same time runs serially).
// Results are deterministic for a given seed, data order and thread count; another thread
// count may change the last bits of float sums. One Cnn must not be used from two threads at
// once, except for concurrent const calls (Forward, Loss), which keep their scratch on the stack.
// Speed: link through the trajcast_nn target, which gives every user -march=native and
// EIGEN_DONT_PARALLELIZE so that all translation units instantiate Eigen's GEMM identically.
#ifndef TRAJCAST_TOOLCHAIN_NN_CNN_H_
#define TRAJCAST_TOOLCHAIN_NN_CNN_H_

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "formats/model_file.h"

namespace trajcast::nn {

using Activation = formats::Activation;  // the schema's, formats/model_file.h

// What joins the conv layers to the dense ones (see the top of this file).
enum class Pool : uint8_t { kMax = 0, kFlatten = 1 };
const char* PoolName(Pool p);    // "max", "flatten"
Pool ParsePool(const std::string& name);  // throws std::runtime_error naming the choices

struct CnnConfig {
  std::vector<uint32_t> filters{24, 32, 64, 128, 256, 512, 1024};  // may be empty with kFlatten
  uint32_t kernel = 3;  // any size >= 1, zero 'same' padding, pad_left = (k-1)/2, stride 1
  std::vector<uint32_t> dense{256, 128, 64};  // hidden dense layers (may be empty)
  uint32_t input_steps = 25;                  // alpha
  uint32_t input_channels = 2;                // per step: 2 = (x, y), 4 = (x, y, w, h)
  uint32_t output_steps = 25;                 // head = 2 * output_steps
  Activation activation = Activation::kLinear;  // conv and hidden dense layers; head is linear
  Pool pool = Pool::kMax;
};

// Throws std::runtime_error naming the problem (no filters with max pool, a zero size, kernel 0,
// ...).
void ValidateConfig(const CnnConfig& config);

// Row-major float matrices; one row per window.
//   inputs  [batch][input_steps*input_channels] = (x0,y0,x1,y1,...), or (x0,y0,w0,h0,x1,...) with
//           4 input channels, in normalised units
//   outputs [batch][output_steps*2] = (x0,y0,...) of the predicted steps
using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// PyTorch's torch.optim.Adam (no amsgrad), bias-corrected:
//   m = b1 m + (1-b1) g;  v = b2 v + (1-b2) g^2;  t += 1
//   p -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps)
// weight_decay > 0 makes it torch.optim.AdamW (decoupled decay of every parameter, first):
//   p *= 1 - lr * weight_decay
struct AdamOptions {
  float lr = 1e-4f, beta1 = 0.9f, beta2 = 0.999f, eps = 1e-8f;
  float weight_decay = 0.0f;
};

// The loss of Loss, LossAndGradients and TrainStep, over a batch of B windows and S output steps
// with errors (ex, ey) = output - target per step, in normalised units:
//   kMse: mean over B, S and both coordinates of e^2 (the paper's; scales ignored).
//   kAde: mean over B and S of sqrt(sx^2 ex^2 + sy^2 ey^2 + kAdeEps): the mean Euclidean
//         displacement per step. With (sx, sy) the output std of the normalisation the loss is in
//         pixels, the ADE metric's units (under an isotropic normalisation sx = sy).
// kAdeEps (squared loss units, px^2 when the scales are the output std) keeps the gradient finite
// where a step's error is 0: the root is at least 1e-3 px and a gradient at most sx per
// coordinate; for an error of 0.1 px (a good step-1 forecast) it changes the loss by 5e-6 px.
enum class LossKind : uint8_t { kMse = 0, kAde = 1 };
inline constexpr double kAdeEps = 1e-6;
struct LossSpec {
  LossKind kind = LossKind::kMse;
  float scale_x = 1.0f, scale_y = 1.0f;  // kAde: finite and > 0, else the loss throws
};

// A named slice of the parameter (or gradient) buffer, e.g. "conv0.weight"; not owned.
struct ParamView {
  std::string name;
  float* data;
  size_t size;
};

class Cnn {
 public:
  // Deterministic init for a seed: PyTorch's default for Conv1d/Linear, i.e. weights and biases
  // uniform in [-1/sqrt(fan_in), 1/sqrt(fan_in)], fan_in = in * kernel (conv) or in (dense).
  // Adam moments start at zero, adam_steps() at 0. Throws on an invalid config.
  Cnn(const CnnConfig& config, uint64_t seed);
  // Copies are independent (parameters, gradients, Adam state; fresh scratch buffers), e.g. to
  // keep the best model seen on the validation set.
  Cnn(const Cnn& other);
  Cnn& operator=(const Cnn& other);
  Cnn(Cnn&& other) noexcept;
  Cnn& operator=(Cnn&& other) noexcept;
  ~Cnn();

  const CnnConfig& config() const { return config_; }
  size_t num_parameters() const { return params_.size(); }

  // 0 = std::thread::hardware_concurrency(). Applies to Forward, LossAndGradients, TrainStep.
  void set_num_threads(uint32_t threads);
  uint32_t num_threads() const;

  // inputs [batch][input_channels*input_steps] -> outputs [batch][2*output_steps]. Throws on a wrong width.
  Matrix Forward(const Matrix& inputs) const;

  // The loss (LossSpec; default the MSE over batch, steps and both coordinates), without gradients.
  double Loss(const Matrix& inputs, const Matrix& targets, const LossSpec& loss = {}) const;

  // The loss, and the gradient of every parameter overwritten with d(loss)/d(parameter). Throws
  // on mismatched shapes, an empty batch or an invalid LossSpec.
  double LossAndGradients(const Matrix& inputs, const Matrix& targets, const LossSpec& loss = {});

  std::vector<ParamView> Parameters();  // same order and sizes as Gradients()
  std::vector<ParamView> Gradients();

  // One Adam step on the batch: LossAndGradients, then the update. Returns the loss before the
  // step.
  float TrainStep(const Matrix& inputs, const Matrix& targets, const AdamOptions& adam,
                  const LossSpec& loss = {});
  // The Adam update alone, from the gradients currently held (e.g. after LossAndGradients).
  void AdamUpdate(const AdamOptions& adam);
  uint64_t adam_steps() const { return adam_steps_; }

  // The runtime layout: CnnLayerShapes() filled with a copy of the weights.
  formats::NetworkSpec ToNetworkSpec(uint32_t first_step) const;

  // Versioned binary: magic "TCNN", version, config (version 3: with the pool; 1 and 2 read as
  // max pool), Adam step, parameters, Adam moments,
  // checksum. Load reads exactly what Save wrote (the stream may continue after it) and throws
  // std::runtime_error on a corrupt, truncated or unknown-version stream.
  void Save(std::ostream& out) const;
  static Cnn Load(std::istream& in);

 private:
  struct Layer {  // a Conv1D or Dense layer inside params_
    bool conv = false;
    uint32_t in = 0, out = 0, kernel = 1;
    bool relu = false;
    size_t weight_offset = 0, bias_offset = 0;
  };
  struct Workspace;  // activations and scratch of one batch, reused across training steps

  Cnn();
  void BuildLayers();
  // Forward for a batch into ws, keeping what backward needs.
  void ForwardInto(const Matrix& inputs, Workspace& ws) const;
  // The first dense layer's input [B][width] (the pool's output, or with kFlatten the last conv
  // layer's, or the inputs', memory seen as one row per window).
  const float* DenseInput(const Matrix& inputs, const Workspace& ws) const;
  void Backward(const Matrix& inputs, Workspace& ws);

  CnnConfig config_;
  std::vector<Layer> layers_;  // convs, then hidden dense layers, then the head
  // Aligned like Eigen's own matrices (EIGEN_MAX_ALIGN_BYTES): Eigen peels the unaligned head of
  // an element-wise loop into scalar code, which the compiler may contract into FMAs while the
  // vector body does not, so with malloc's 16-byte alignment the last bits of Adam's update
  // depended on where the heap put the buffers (two models training on two threads got other
  // addresses than the same runs one after another, and other results).
  using FloatBuffer = std::vector<float, Eigen::aligned_allocator<float>>;
  FloatBuffer params_, grads_, adam_m_, adam_v_;
  uint64_t adam_steps_ = 0;
  uint32_t threads_ = 0;
  std::unique_ptr<Workspace> ws_;  // training scratch; never shared between copies
};

}  // namespace trajcast::nn

#endif  // TRAJCAST_TOOLCHAIN_NN_CNN_H_
