#include <cmath>

#include "toolchain/nn/cnn.h"
#include "toolchain/nn/thread_pool.h"

// Cnn::AdamUpdate and Cnn::TrainStep.
namespace trajcast::nn {

using detail::Index;
using detail::ParallelRange;
using detail::ThreadCount;

void Cnn::AdamUpdate(const AdamOptions& adam) {
  ++adam_steps_;
  const double t = static_cast<double>(adam_steps_);
  const float step_size = static_cast<float>(adam.lr / (1.0 - std::pow(double{adam.beta1}, t)));
  const float bc2_sqrt = static_cast<float>(std::sqrt(1.0 - std::pow(double{adam.beta2}, t)));
  const float b1 = adam.beta1, b2 = adam.beta2, eps = adam.eps;
  const float c1 = 1.0f - b1, c2 = 1.0f - b2;
  const float decay = 1.0f - adam.lr * adam.weight_decay;
  const auto n = static_cast<Index>(params_.size());
  const int threads = n > (1 << 16) ? ThreadCount(threads_) : 1;
  // Eigen arrays, so the update vectorises (sqrt and division included).
  ParallelRange(n, 4096, threads, [&](Index begin, Index end) {
    using Arr = Eigen::Map<Eigen::ArrayXf>;
    const Index len = end - begin;
    Arr p(params_.data() + begin, len), m(adam_m_.data() + begin, len);
    Arr v(adam_v_.data() + begin, len);
    const Eigen::Map<const Eigen::ArrayXf> g(grads_.data() + begin, len);
    if (decay != 1.0f) p *= decay;
    m = b1 * m + c1 * g;
    v = b2 * v + c2 * g.square();
    p -= step_size * m / (v.sqrt() / bc2_sqrt + eps);
  });
}

float Cnn::TrainStep(const Matrix& inputs, const Matrix& targets, const AdamOptions& adam, const LossSpec& loss_spec) {
  const double loss = LossAndGradients(inputs, targets, loss_spec);
  AdamUpdate(adam);
  return static_cast<float>(loss);
}

}  // namespace trajcast::nn
