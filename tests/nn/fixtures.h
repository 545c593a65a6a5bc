// Small fixtures of the CNN tests: random matrices and small configurations.
#ifndef TRAJCAST_TESTS_NN_FIXTURES_H_
#define TRAJCAST_TESTS_NN_FIXTURES_H_

#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include "toolchain/nn/cnn.h"

namespace trajcast::nn::testing {

inline Matrix RandomMatrix(Eigen::Index rows, Eigen::Index cols, uint64_t seed, float scale = 1.0f) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> normal(0.0f, scale);
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = normal(rng);
  return m;
}

inline CnnConfig SmallConfig(std::vector<uint32_t> filters, uint32_t kernel, std::vector<uint32_t> dense,
                             uint32_t input_steps, uint32_t output_steps, Activation activation = Activation::kLinear,
                             Pool pool = Pool::kMax) {
  CnnConfig c;
  c.pool = pool;
  c.filters = std::move(filters);
  c.kernel = kernel;
  c.dense = std::move(dense);
  c.input_steps = input_steps;
  c.output_steps = output_steps;
  c.activation = activation;
  return c;
}

}  // namespace trajcast::nn::testing

#endif  // TRAJCAST_TESTS_NN_FIXTURES_H_
