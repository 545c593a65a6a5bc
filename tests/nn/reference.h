// trajcast::nn::Cnn's parameters as the shared double-precision reference sees them
// (tests/support/reference_cnn.h): forward pass and loss (MSE or ADE), to check the CNN and its
// gradients. Flatten is written here: the conv part runs through RefRun, which returns [T][C]
// time-major, and those T*C values, in that order, are the input of the dense part.
#ifndef TRAJCAST_TESTS_NN_REFERENCE_H_
#define TRAJCAST_TESTS_NN_REFERENCE_H_

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "tests/support/reference_cnn.h"
#include "toolchain/nn/cnn.h"

namespace trajcast::nn::testing {

// Parameters in Cnn::Parameters() order: conv0.weight, conv0.bias, ..., head.weight, head.bias.
struct RefNet {
  CnnConfig config;
  std::vector<std::vector<double>> tensors;
};

inline RefNet MakeRef(Cnn& cnn) {
  RefNet ref;
  ref.config = cnn.config();
  for (const ParamView& p : cnn.Parameters()) ref.tensors.emplace_back(p.data, p.data + p.size);
  return ref;
}

// One window: x [steps][input_channels] -> [2 * output_steps], through the shared double
// reference (tests/support/reference_cnn.h), reading the parameters in place (gradient checks
// perturb them).
inline std::vector<double> RefForwardOne(const RefNet& net, const double* x) {
  const CnnConfig& c = net.config;
  const bool relu = c.activation == Activation::kRelu;
  std::vector<trajcast::testing::RefLayer> layers;
  size_t tensor = 0, channels = c.input_channels;
  auto add = [&](formats::LayerKind kind, size_t out, size_t kernel, bool act) {
    trajcast::testing::RefLayer l;
    l.kind = kind;
    l.in = channels;
    l.out = out;
    l.kernel = kernel;
    l.relu = act;
    if (kind != formats::LayerKind::kGlobalMaxPool1D) {
      l.weights = net.tensors[tensor++].data();
      l.bias = net.tensors[tensor++].data();
    }
    layers.push_back(l);
    channels = out;
  };
  for (uint32_t f : c.filters) add(formats::LayerKind::kConv1D, f, c.kernel, relu);
  std::vector<double> h(x, x + c.input_channels * c.input_steps);
  if (c.pool == Pool::kMax) {
    add(formats::LayerKind::kGlobalMaxPool1D, channels, 0, false);
  } else {
    h = trajcast::testing::RefRun(layers, h, c.input_steps);  // [T][C], time-major
    layers.clear();
    channels *= c.input_steps;
  }
  for (uint32_t d : c.dense) add(formats::LayerKind::kDense, d, 0, relu);
  add(formats::LayerKind::kDense, 2 * c.output_steps, 0, false);
  return trajcast::testing::RefRun(layers, h, c.input_steps);
}

inline std::vector<std::vector<double>> RefForward(const RefNet& net, const Matrix& inputs) {
  std::vector<std::vector<double>> out;
  std::vector<double> x(inputs.cols());
  for (Eigen::Index r = 0; r < inputs.rows(); ++r) {
    for (Eigen::Index j = 0; j < inputs.cols(); ++j) x[j] = inputs(r, j);
    out.push_back(RefForwardOne(net, x.data()));
  }
  return out;
}

// MSE: the mean over batch, steps and both coordinates of the squared error. ADE: the mean over
// batch and steps of sqrt(sx^2 ex^2 + sy^2 ey^2 + kAdeEps), written from LossSpec's definition.
inline double RefLoss(const RefNet& net, const Matrix& inputs, const Matrix& targets, const LossSpec& loss = {}) {
  const auto y = RefForward(net, inputs);
  double sum = 0;
  for (Eigen::Index r = 0; r < targets.rows(); ++r) {
    for (Eigen::Index j = 0; j < targets.cols(); j += 2) {
      const double ex = y[r][j] - targets(r, j), ey = y[r][j + 1] - targets(r, j + 1);
      if (loss.kind == LossKind::kMse) {
        sum += ex * ex + ey * ey;
      } else {
        const double sx = loss.scale_x, sy = loss.scale_y;
        sum += std::sqrt(sx * sx * ex * ex + sy * sy * ey * ey + kAdeEps);
      }
    }
  }
  const double terms = static_cast<double>(targets.size()) / (loss.kind == LossKind::kMse ? 1.0 : 2.0);
  return sum / terms;
}

}  // namespace trajcast::nn::testing

#endif  // TRAJCAST_TESTS_NN_REFERENCE_H_
