// Model files built in the tests, and a double-precision reference forward pass written
// independently of the runtime (straight from the schema's definitions), to check it against.
#ifndef TRAJCAST_TESTS_SUPPORT_MODEL_FIXTURES_H_
#define TRAJCAST_TESTS_SUPPORT_MODEL_FIXTURES_H_

#include <cstdint>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "formats/model_file.h"
#include "trajcast/forecaster.h"
#include "tests/support/reference_cnn.h"

namespace trajcast::testing {

// Every kernel path this build carries and this CPU runs (tests run each against the reference).
inline std::vector<KernelPath> KernelPaths() {
  std::vector<KernelPath> paths;
  for (KernelPath p : {KernelPath::kScalar, KernelPath::kAvx2, KernelPath::kAvx512, KernelPath::kNeon, KernelPath::kCortexM7}) {
    if (Forecaster::KernelPathAvailable(p)) paths.push_back(p);
  }
  return paths;
}

// Fills every layer's weights and biases with uniform values in [-scale/sqrt(fan_in), +...].
inline void FillRandom(formats::NetworkSpec& net, uint32_t seed, double scale = 1.0) {
  std::mt19937 rng(seed);
  for (formats::LayerSpec& l : net.layers) {
    if (l.kind == formats::LayerKind::kGlobalMaxPool1D || l.kind == formats::LayerKind::kFlatten) continue;
    const size_t fan_in = l.kind == formats::LayerKind::kConv1D ? size_t{l.in} * l.kernel_size : l.in;
    const size_t count = l.kind == formats::LayerKind::kConv1D ? size_t{l.out} * l.kernel_size * l.in
                                                               : size_t{l.out} * l.in;
    std::uniform_real_distribution<float> u(static_cast<float>(-scale / std::sqrt(double(fan_in))),
                                            static_cast<float>(scale / std::sqrt(double(fan_in))));
    l.weights.resize(count);
    l.bias.resize(l.out);
    for (float& w : l.weights) w = u(rng);
    for (float& b : l.bias) b = u(rng);
  }
}

struct SmallModelOptions {
  Strategy strategy = Strategy::kJoint;
  uint32_t alpha = 8;
  uint32_t beta = 14;
  std::vector<uint32_t> filters{4, 6};
  uint32_t kernel = 3;
  std::vector<uint32_t> dense{5};
  formats::Activation activation = formats::Activation::kRelu;
  uint32_t block = 2;  // independent: steps per network (the last one takes the rest)
  uint32_t seed = 1;
  bool relative = true;
  bool box_inputs = false;  // schema 1.3: 4 input channels (x, y, w, h)
  // Schema 1.6: kFlatten ends the convs with a Flatten (filters may then be empty: an MLP).
  formats::LayerKind pool = formats::LayerKind::kGlobalMaxPool1D;
};

// A complete model spec for a strategy, with random weights and non-trivial normalisation.
inline formats::ModelSpec SmallModel(const SmallModelOptions& o) {
  formats::ModelSpec spec;
  spec.alpha = o.alpha;
  spec.beta = o.beta;
  spec.strategy = o.strategy;
  const uint32_t horizon = o.beta - o.alpha;
  auto make = [&](uint32_t first, uint32_t steps, uint32_t seed) {
    formats::NetworkSpec n;
    n.first_step = first;
    n.output_steps = steps;
    n.layers = formats::CnnLayerShapes(o.filters, o.kernel, o.dense, steps, o.activation, o.box_inputs ? 4 : 2, o.pool,
                                       o.alpha);
    FillRandom(n, seed);
    return n;
  };
  switch (o.strategy) {
    case Strategy::kJoint: spec.networks.push_back(make(0, horizon, o.seed)); break;
    case Strategy::kIterative: spec.networks.push_back(make(0, 1, o.seed)); break;
    case Strategy::kIndependent:
      for (uint32_t first = 0, i = 0; first < horizon; first += o.block, ++i) {
        spec.networks.push_back(make(first, std::min(o.block, horizon - first), o.seed + i));
      }
      break;
  }
  spec.normalization.relative_to_last = o.relative;
  spec.normalization.input_mean = {-3.0f, 1.5f};
  spec.normalization.input_std = {20.0f, 8.0f};
  spec.normalization.output_mean = {2.0f, -1.0f};
  spec.normalization.output_std = {15.0f, 6.0f};
  if (o.box_inputs) {
    spec.input_features = formats::BoxInputFeatures();
    spec.normalization.input_mean = {-3.0f, 1.5f, 60.0f, 40.0f};
    spec.normalization.input_std = {20.0f, 8.0f, 25.0f, 12.0f};
  }
  spec.provenance.tool_version = "test";
  spec.provenance.method = "test";
  return spec;
}

// A joint-strategy CNN (alpha 25, beta 50, kernel 3) of the given layers, with random weights.
inline formats::ModelSpec JointModel(const std::vector<uint32_t>& filters, const std::vector<uint32_t>& dense,
                                     formats::Activation activation, uint32_t seed, double scale) {
  formats::ModelSpec spec;
  spec.alpha = 25;
  spec.beta = 50;
  spec.strategy = Strategy::kJoint;
  formats::NetworkSpec n;
  n.output_steps = 25;
  n.layers = formats::CnnLayerShapes(filters, 3, dense, 25, activation);
  FillRandom(n, seed, scale);
  spec.networks.push_back(std::move(n));
  return spec;
}

// The paper's CNN: 7 conv layers 24..1024, kernel 3, dense 256/128/64, joint head of 25 steps.
inline formats::ModelSpec PaperJointModel(uint32_t seed = 7) {
  return JointModel({24, 32, 64, 128, 256, 512, 1024}, {256, 128, 64}, formats::Activation::kLinear, seed, 1.0);
}

// What `trajcast train` + `trajcast export` write by default (train::DefaultCnnOptions, run.h):
// an ensemble of 5 members (schema 1.6) of Conv1D 16-32-32, kernel 3, ReLU, Flatten, dense 32,
// joint head of 25 steps, layer form (ReLU does not fold), on the constant-velocity residual
// (schema 1.1), inputs (x, y) (train's default --inputs xy); random weights, member k from seed + k;
// scale 2: a gain of about 1 per ReLU layer, so activations keep their scale.
inline formats::ModelSpec DefaultTrainModel(uint32_t seed = 11) {
  formats::ModelSpec spec;
  spec.alpha = 25;
  spec.beta = 50;
  spec.strategy = Strategy::kJoint;
  spec.ensemble_size = 5;
  for (uint32_t k = 0; k < spec.ensemble_size; ++k) {
    formats::NetworkSpec n;
    n.output_steps = 25;
    n.layers = formats::CnnLayerShapes({16, 32, 32}, 3, {32}, 25, formats::Activation::kRelu, 2,
                                       formats::LayerKind::kFlatten, 25);
    FillRandom(n, seed + k, 2.0);
    spec.networks.push_back(std::move(n));
  }
  spec.normalization.residual_base = formats::ResidualBase::kConstantVelocity;
  return spec;
}

// The same model with every hidden activation subnormal (a float below 2^-126 = 1.18e-38): in
// each network the first layer's weights and biases and every later hidden layer's biases scaled
// by 2^-130, so by ReLU's homogeneity each hidden activation is the normal model's times 2^-130
// (subnormal while the normal one is below 16); the head's weights kept and its biases zeroed, so
// the network adds about 1e-39 to the output: the forecast is the residual base (constant
// velocity; output_mean plus the reference point on a model without one). Every value finite, the verifier accepts
// it. Without flush-to-zero each operation on such values takes a microcode assist on x86.
inline formats::ModelSpec SubnormalModel(formats::ModelSpec spec) {
  const float tiny = std::ldexp(1.0f, -130);
  for (formats::NetworkSpec& n : spec.networks) {
    bool first = true;
    for (size_t i = 0; i < n.layers.size(); ++i) {
      formats::LayerSpec& l = n.layers[i];
      if (l.weights.empty()) continue;  // the pool or Flatten
      const bool head = i + 1 == n.layers.size();
      if (first) {
        for (float& w : l.weights) w *= tiny;
      }
      for (float& b : l.bias) b = head ? 0.0f : b * tiny;
      first = false;
    }
  }
  return spec;
}

// ---- double-precision reference -------------------------------------------------------------

// IEEE 754 binary16 bits -> their exact value (finite halves; the runtime refuses the rest).
inline double HalfToDouble(uint16_t h) {
  const int e = (h >> 10) & 0x1f, m = h & 0x3ff;
  const double v = e == 0 ? std::ldexp(double(m), -24) : std::ldexp(1.0 + m / 1024.0, e - 15);
  return (h & 0x8000) ? -v : v;
}

// The folded op straight from the schema's formula (weights as stored in any layout, fp16
// decoded exactly, int8 as q x its kernel and channel's scale).
inline std::vector<double> RefFolded(const formats::LayerSpec& l, const std::vector<double>& x) {
  // The stored weight at index i (of kernel k, channel c), decoded exactly.
  auto weight = [&](size_t i, size_t k, size_t c) -> double {
    if (l.weight_type == formats::WeightType::kFloat32) return l.weights[i];
    if (l.weight_type == formats::WeightType::kInt8) return double(l.weights_i8[i]) * double(l.weight_scales[k * l.out + c]);
    return HalfToDouble(l.weights_f16[i]);
  };
  const long T = l.steps, R = l.window, left = l.window_left;
  std::vector<double> y(l.out, -1e300);
  for (long t = 0; t < T; ++t) {
    const size_t k = l.kernel_of_step[size_t(t)];
    for (size_t c = 0; c < l.out; ++c) {
      double acc = l.bias[k * l.out + c];
      for (long d = 0; d < R; ++d) {
        const long u = t - left + d;
        if (u < 0 || u >= T) continue;
        for (size_t i = 0; i < l.in; ++i) {
          acc += weight(formats::FoldedWeightIndex(l, k, size_t(d), i, c), k, c) * x[size_t(u) * l.in + i];
        }
      }
      y[c] = std::max(y[c], acc);
    }
  }
  return y;
}

// A model file's network through the shared reference (tests/support/reference_cnn.h).
inline std::vector<double> RefNetwork(const formats::NetworkSpec& n, std::vector<double> x, size_t steps) {
  std::vector<std::vector<double>> tensors;  // double copies; RefLayer points into them
  tensors.reserve(2 * n.layers.size());
  std::vector<RefLayer> layers;
  for (const formats::LayerSpec& l : n.layers) {
    if (l.kind == formats::LayerKind::kFlatten) {  // schema 1.6: [T][C] row-major is the [T * C] vector
      x = RefRun(layers, std::move(x), steps);
      layers.clear();
      continue;
    }
    if (l.kind == formats::LayerKind::kFoldedConvPool) {  // the schema's formula, not a layer chain
      x = RefRun(layers, std::move(x), steps);
      layers.clear();
      x = RefFolded(l, x);
      continue;
    }
    RefLayer r;
    r.kind = l.kind;
    r.in = l.in;
    r.out = l.out;
    r.kernel = l.kernel_size;
    r.relu = l.activation == formats::Activation::kRelu;
    std::vector<double>& w = tensors.emplace_back(l.weights.begin(), l.weights.end());
    if (l.kind == formats::LayerKind::kDense && l.weight_type == formats::WeightType::kFloat16) {  // schema 1.5
      w.clear();
      for (uint16_t h : l.weights_f16) w.push_back(HalfToDouble(h));
    }
    if (l.kind == formats::LayerKind::kDense && l.weight_type == formats::WeightType::kInt8) {  // schema 1.6
      w.clear();
      for (size_t i = 0; i < l.weights_i8.size(); ++i) w.push_back(double(l.weights_i8[i]) * double(l.weight_scales[i / l.in]));
    }
    if (l.kind == formats::LayerKind::kConv1D && l.weight_layout != formats::WeightLayout::kPlain) {
      for (size_t o = 0; o < l.out; ++o)  // back to the plain order the shared reference reads
        for (size_t k = 0; k < l.kernel_size; ++k)
          for (size_t i = 0; i < l.in; ++i)
            w[(o * l.kernel_size + k) * l.in + i] =
                l.weights[formats::ConvWeightIndex(l.weight_layout, l.kernel_size, l.in, o, k, i)];
    }
    r.weights = w.data();
    r.bias = tensors.emplace_back(l.bias.begin(), l.bias.end()).data();
    layers.push_back(r);
  }
  return RefRun(layers, std::move(x), steps);
}

// One layer alone: Conv1D x [steps][in] -> [steps][out]; Dense x [in] -> [out].
inline std::vector<double> RefConv1D(const formats::LayerSpec& l, const std::vector<double>& x, size_t steps) {
  formats::NetworkSpec n;
  n.layers = {l};
  return RefNetwork(n, x, steps);
}
inline std::vector<double> RefDense(const formats::LayerSpec& l, const std::vector<double>& x) {
  formats::NetworkSpec n;
  n.layers = {l};
  return RefNetwork(n, x, 1);
}

// past: [alpha][2] pixels, oldest first -> [horizon][2] pixels. box: [alpha][2] (w, h) pixels,
// read when the spec has box inputs (schema 1.3: the network sees (x, y, w, h) per step, the box
// channels standardised by input_mean/std[2..3], never relative).
inline std::vector<double> RefForecast(const formats::ModelSpec& spec, const std::vector<double>& past,
                                       const std::vector<double>& box = {});

// Schema 1.6: member m of an ensemble spec as a model of its own (networks [m*N, (m+1)*N)).
inline formats::ModelSpec EnsembleMember(const formats::ModelSpec& spec, uint32_t m) {
  formats::ModelSpec one = spec;
  const size_t k = spec.ensemble_size == 0 ? 1 : spec.ensemble_size, n = spec.networks.size() / k;
  one.ensemble_size = 1;
  one.networks.assign(spec.networks.begin() + long(m * n), spec.networks.begin() + long((m + 1) * n));
  return one;
}

// Schema 1.6: an ensemble's forecast, the mean of its members' (each RefForecast) in double.
inline std::vector<double> RefEnsembleForecast(const formats::ModelSpec& spec, const std::vector<double>& past,
                                               const std::vector<double>& box = {}) {
  const uint32_t k = spec.ensemble_size == 0 ? 1 : spec.ensemble_size;
  std::vector<double> mean;
  for (uint32_t m = 0; m < k; ++m) {
    const std::vector<double> one = RefForecast(EnsembleMember(spec, m), past, box);
    if (mean.empty()) mean.assign(one.size(), 0.0);
    for (size_t i = 0; i < one.size(); ++i) mean[i] += one[i] / k;
  }
  return mean;
}

// One member's forecast (an ensemble spec: RefEnsembleForecast).
inline std::vector<double> RefForecast(const formats::ModelSpec& spec, const std::vector<double>& past,
                                       const std::vector<double>& box) {
  if (spec.ensemble_size > 1) return RefEnsembleForecast(spec, past, box);
  const auto& nz = spec.normalization;
  const size_t alpha = spec.alpha, horizon = spec.beta - spec.alpha;
  const size_t ch = spec.input_features.size() == 4 ? 4 : 2;
  std::vector<double> out(2 * horizon);
  const bool cv = nz.residual_base == formats::ResidualBase::kConstantVelocity;
  auto run = [&](const formats::NetworkSpec& net, const std::vector<double>& window, double* dst, size_t first) {
    const double rx = nz.relative_to_last ? window[2 * (alpha - 1)] : 0.0;
    const double ry = nz.relative_to_last ? window[2 * (alpha - 1) + 1] : 0.0;
    std::vector<double> in(ch * alpha);
    for (size_t t = 0; t < alpha; ++t) {
      in[ch * t] = (window[2 * t] - rx - nz.input_mean[0]) / nz.input_std[0];
      in[ch * t + 1] = (window[2 * t + 1] - ry - nz.input_mean[1]) / nz.input_std[1];
      for (size_t c = 2; c < ch; ++c) in[ch * t + c] = (box.at(2 * t + c - 2) - nz.input_mean[c]) / nz.input_std[c];
    }
    const std::vector<double> y = RefNetwork(net, in, alpha);
    // Schema 1.1 residual base: the constant-velocity extrapolation of the window.
    const size_t last = alpha - 1, span = nz.velocity_span;
    const double bx = cv ? window[2 * last] : rx, by = cv ? window[2 * last + 1] : ry;
    const double vx = cv ? (window[2 * last] - window[2 * (last - span)]) / double(span) : 0.0;
    const double vy = cv ? (window[2 * last + 1] - window[2 * (last - span) + 1]) / double(span) : 0.0;
    for (size_t s = 0; s < net.output_steps; ++s) {
      const double ahead = double(first + s + 1);
      dst[2 * s] = y[2 * s] * nz.output_std[0] + nz.output_mean[0] + bx + ahead * vx;
      dst[2 * s + 1] = y[2 * s + 1] * nz.output_std[1] + nz.output_mean[1] + by + ahead * vy;
    }
  };
  if (spec.strategy == Strategy::kIterative) {
    std::vector<double> window = past;
    for (size_t s = 0; s < horizon; ++s) {
      run(spec.networks[0], window, &out[2 * s], 0);
      window.erase(window.begin(), window.begin() + 2);
      window.push_back(out[2 * s]);
      window.push_back(out[2 * s + 1]);
    }
  } else {
    for (const auto& net : spec.networks) run(net, past, &out[2 * net.first_step], net.first_step);
  }
  return out;
}

// Model bytes in storage aligned for the runtime (std::vector<uint8_t> data is malloc-aligned,
// but be explicit: a test that misaligns on purpose offsets into this).
struct AlignedBytes {
  std::vector<uint64_t> storage;
  size_t size = 0;
  explicit AlignedBytes(const std::vector<uint8_t>& bytes) : storage((bytes.size() + 7) / 8 + 1), size(bytes.size()) {
    if (!bytes.empty()) std::memcpy(storage.data(), bytes.data(), bytes.size());
  }
  const uint8_t* data() const { return reinterpret_cast<const uint8_t*>(storage.data()); }
  uint8_t* data() { return reinterpret_cast<uint8_t*>(storage.data()); }
};

// A 16-byte aligned arena of n bytes.
struct Arena {
  std::vector<uint64_t> storage;
  size_t size;
  explicit Arena(size_t n) : storage(n / 8 + 4), size(n) {}
  uint8_t* data() {
    auto p = reinterpret_cast<uintptr_t>(storage.data());
    return reinterpret_cast<uint8_t*>((p + 15) / 16 * 16);
  }
};

}  // namespace trajcast::testing

#endif  // TRAJCAST_TESTS_SUPPORT_MODEL_FIXTURES_H_
