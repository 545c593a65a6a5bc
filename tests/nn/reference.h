// A straightforward double-precision CNN, written from the layer definitions alone (plain loops,
// no Eigen products), to check trajcast::nn::Cnn against.
#ifndef TRAJCAST_TESTS_NN_REFERENCE_H_
#define TRAJCAST_TESTS_NN_REFERENCE_H_

#include <algorithm>
#include <cstddef>
#include <vector>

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

// One window: x [steps][2] -> [2 * output_steps].
inline std::vector<double> RefForwardOne(const RefNet& net, const double* x) {
  const CnnConfig& c = net.config;
  const int steps = static_cast<int>(c.input_steps);
  const int k = static_cast<int>(c.kernel);
  const int pad = (k - 1) / 2;
  const bool relu = c.activation == Activation::kRelu;
  std::vector<double> a(x, x + 2 * steps);  // [t][channel]
  int channels = 2;
  size_t tensor = 0;
  for (uint32_t f : c.filters) {
    const std::vector<double>& w = net.tensors[tensor++];  // [out][k][in]
    const std::vector<double>& b = net.tensors[tensor++];
    const int out = static_cast<int>(f);
    std::vector<double> y(static_cast<size_t>(steps) * out);
    for (int t = 0; t < steps; ++t) {
      for (int o = 0; o < out; ++o) {
        double s = b[o];
        for (int j = 0; j < k; ++j) {
          const int src = t + j - pad;
          if (src < 0 || src >= steps) continue;
          for (int i = 0; i < channels; ++i) {
            s += w[(static_cast<size_t>(o) * k + j) * channels + i] * a[src * channels + i];
          }
        }
        y[static_cast<size_t>(t) * out + o] = relu ? std::max(s, 0.0) : s;
      }
    }
    a.swap(y);
    channels = out;
  }
  std::vector<double> h(channels);
  for (int ch = 0; ch < channels; ++ch) {
    double best = a[ch];
    for (int t = 1; t < steps; ++t) best = std::max(best, a[t * channels + ch]);
    h[ch] = best;
  }
  auto dense = [&](int out, bool act) {
    const std::vector<double>& w = net.tensors[tensor++];  // [out][in]
    const std::vector<double>& b = net.tensors[tensor++];
    std::vector<double> y(out);
    for (int o = 0; o < out; ++o) {
      double s = b[o];
      for (size_t i = 0; i < h.size(); ++i) s += w[o * h.size() + i] * h[i];
      y[o] = act ? std::max(s, 0.0) : s;
    }
    h.swap(y);
  };
  for (uint32_t d : c.dense) dense(static_cast<int>(d), relu);
  dense(static_cast<int>(2 * c.output_steps), false);
  return h;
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

// Mean over batch, steps and both coordinates.
inline double RefLoss(const RefNet& net, const Matrix& inputs, const Matrix& targets) {
  const auto y = RefForward(net, inputs);
  double sum = 0;
  for (Eigen::Index r = 0; r < targets.rows(); ++r) {
    for (Eigen::Index j = 0; j < targets.cols(); ++j) {
      const double e = y[r][j] - targets(r, j);
      sum += e * e;
    }
  }
  return sum / static_cast<double>(targets.size());
}

}  // namespace trajcast::nn::testing

#endif  // TRAJCAST_TESTS_NN_REFERENCE_H_
