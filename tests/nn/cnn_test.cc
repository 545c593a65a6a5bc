// trajcast::nn::Cnn against a double-precision reference (tests/nn/reference.h): forward pass,
// gradients by central differences, Adam (checkpoints, determinism and layout: cnn_state_test.cc).
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "tests/nn/fixtures.h"
#include "tests/nn/reference.h"
#include "toolchain/nn/cnn.h"

namespace trajcast::nn {
namespace {

using testing::MakeRef;
using testing::RandomMatrix;
using testing::SmallConfig;
using testing::RefForward;
using testing::RefLoss;
using testing::RefNet;

// Central differences of the double-precision reference loss, h = 1e-6 * max(1, |p|), against
// the float analytic gradient of every parameter. Tolerance, per tensor:
//   max_j |g_j - fd_j| <= 1e-5 * max_j |fd_j| + 1e-9
// (the FD error is ~1e-10; what remains is float rounding in our forward and backward, observed
// at most 2.3e-7 of the tensor maximum).
void CheckGradients(const CnnConfig& config, uint64_t seed, Eigen::Index batch, const LossSpec& spec = {}) {
  Cnn cnn(config, seed);
  cnn.set_num_threads(1);
  const Matrix x = RandomMatrix(batch, config.input_channels * config.input_steps, seed + 1);
  const Matrix y = RandomMatrix(batch, 2 * config.output_steps, seed + 2);
  const double loss = cnn.LossAndGradients(x, y, spec);
  RefNet ref = MakeRef(cnn);
  CHECK(loss == doctest::Approx(RefLoss(ref, x, y, spec)).epsilon(1e-5));
  CHECK(cnn.Loss(x, y, spec) == doctest::Approx(loss).epsilon(1e-6));
  const std::vector<ParamView> grads = cnn.Gradients();
  REQUIRE(grads.size() == ref.tensors.size());
  for (size_t ti = 0; ti < grads.size(); ++ti) {
    std::vector<double>& p = ref.tensors[ti];
    double max_err = 0, max_fd = 0;
    for (size_t j = 0; j < p.size(); ++j) {
      const double orig = p[j];
      const double h = 1e-6 * std::max(1.0, std::abs(orig));
      p[j] = orig + h;
      const double plus = RefLoss(ref, x, y, spec);
      p[j] = orig - h;
      const double minus = RefLoss(ref, x, y, spec);
      p[j] = orig;
      const double fd = (plus - minus) / (2 * h);
      max_fd = std::max(max_fd, std::abs(fd));
      max_err = std::max(max_err, std::abs(fd - static_cast<double>(grads[ti].data[j])));
    }
    INFO(grads[ti].name << ": max |analytic - fd| = " << max_err << ", max |fd| = " << max_fd);
    CHECK(max_fd > 0);  // a test that cannot see the gradient proves nothing
    CHECK(max_err <= 1e-5 * max_fd + 1e-9);
  }
}

TEST_SUITE("nn.gradients") {
  TEST_CASE("conv gradients with kernel 1 match central differences") {
    CheckGradients(SmallConfig({4, 3}, 1, {5}, 6, 2), 11, 3);
  }
  TEST_CASE("conv gradients with kernel 3 match central differences") {
    CheckGradients(SmallConfig({4, 5, 3}, 3, {5}, 7, 3), 12, 3);
  }
  TEST_CASE("conv gradients with kernel 5 match central differences") {
    CheckGradients(SmallConfig({3, 4}, 5, {4}, 8, 2), 13, 3);
  }
  TEST_CASE("conv gradients with the even kernel 4 (one zero left, two right) match") {
    CheckGradients(SmallConfig({3, 4}, 4, {4}, 7, 2), 14, 3);
  }
  TEST_CASE("conv gradients for a sequence shorter than the kernel match") {
    SUBCASE("two steps, kernel 5") { CheckGradients(SmallConfig({3, 2}, 5, {3}, 2, 1), 15, 2); }
    SUBCASE("one step, kernel 4") { CheckGradients(SmallConfig({3}, 4, {}, 1, 1), 16, 2); }
  }
  TEST_CASE("dense gradients match central differences") {
    CheckGradients(SmallConfig({3}, 3, {6, 5, 4}, 5, 2), 17, 4);
  }
  TEST_CASE("a head straight after the pool (no hidden dense layer) has correct gradients") {
    CheckGradients(SmallConfig({4, 3}, 3, {}, 5, 3), 18, 3);
  }
  TEST_CASE("max-pool gradients match central differences over a long sequence") {
    // Many time steps per channel, so the argmax moves around between windows and channels.
    CheckGradients(SmallConfig({2, 6}, 3, {3}, 25, 2), 19, 5);
  }
  TEST_CASE("relu gradients match central differences") {
    CheckGradients(SmallConfig({5, 6}, 3, {7, 4}, 6, 2, Activation::kRelu), 20, 4);
  }
  TEST_CASE("a one-step head (the iterative strategy) has correct gradients") {
    CheckGradients(SmallConfig({4, 4}, 3, {4}, 6, 1), 21, 3);
  }

  // ADE: sx != sy, so a swapped or missing scale shows; targets of unit size against outputs
  // near 0 keep every step's error well away from the root's kink.
  LossSpec Ade(float sx, float sy) {
    LossSpec spec;
    spec.kind = LossKind::kAde;
    spec.scale_x = sx;
    spec.scale_y = sy;
    return spec;
  }
  TEST_CASE("ADE loss gradients match central differences") {
    SUBCASE("conv, max pool, per-axis scales") { CheckGradients(SmallConfig({4, 5}, 3, {5}, 7, 3), 31, 4, Ade(3.0f, 0.5f)); }
    SUBCASE("relu, isotropic scale") {
      CheckGradients(SmallConfig({5, 6}, 3, {7, 4}, 6, 4, Activation::kRelu), 32, 4, Ade(12.5f, 12.5f));
    }
    SUBCASE("one-step head") { CheckGradients(SmallConfig({4}, 3, {4}, 6, 1), 33, 5, Ade(2.0f, 1.0f)); }
    SUBCASE("flatten head") {
      CheckGradients(SmallConfig({3, 4}, 3, {5}, 6, 3, Activation::kRelu, Pool::kFlatten), 34, 4, Ade(0.7f, 1.9f));
    }
  }
  TEST_CASE("flatten gradients match central differences") {
    SUBCASE("two conv layers, kernel 3, relu") {
      CheckGradients(SmallConfig({4, 3}, 3, {6}, 7, 2, Activation::kRelu, Pool::kFlatten), 41, 3);
    }
    SUBCASE("even kernel, no hidden dense layer") {
      CheckGradients(SmallConfig({3, 4}, 4, {}, 5, 2, Activation::kLinear, Pool::kFlatten), 42, 3);
    }
    SUBCASE("no conv layer: an MLP on the window") {
      CheckGradients(SmallConfig({}, 3, {8, 5}, 6, 3, Activation::kRelu, Pool::kFlatten), 43, 4);
    }
    SUBCASE("no conv and no hidden layer: a linear map of the window") {
      CheckGradients(SmallConfig({}, 3, {}, 5, 2, Activation::kLinear, Pool::kFlatten), 44, 3);
    }
    SUBCASE("four input channels") {
      CnnConfig c = SmallConfig({3}, 3, {4}, 5, 2, Activation::kRelu, Pool::kFlatten);
      c.input_channels = 4;
      CheckGradients(c, 45, 3);
      c.filters.clear();
      CheckGradients(c, 46, 3);
    }
  }

  TEST_CASE("the ADE loss is the mean Euclidean step error in scaled units, finite at zero error") {
    Cnn cnn(SmallConfig({3}, 3, {}, 4, 2), 5);
    const Matrix x = RandomMatrix(2, 8, 1);
    const Matrix y = cnn.Forward(x);
    Matrix t = y;
    t(0, 0) -= 0.3f;  // window 0, step 0: ex = 0.3, ey = 0.4
    t(0, 1) -= 0.4f;
    t(1, 3) += 1.0f;  // window 1, step 1: ey = -1
    const LossSpec spec = Ade(2.0f, 2.0f);
    const double e00 = 2.0 * std::hypot(static_cast<double>(y(0, 0)) - t(0, 0), static_cast<double>(y(0, 1)) - t(0, 1));
    const double e11 = 2.0 * std::abs(static_cast<double>(y(1, 3)) - t(1, 3));
    // The two exact steps each contribute sqrt(kAdeEps).
    const double expected = (std::sqrt(e00 * e00 + kAdeEps) + std::sqrt(e11 * e11 + kAdeEps) + 2 * std::sqrt(kAdeEps)) / 4;
    CHECK(cnn.Loss(x, t, spec) == doctest::Approx(expected).epsilon(1e-6));
    CHECK(e00 == doctest::Approx(1.0).epsilon(1e-6));
    CHECK(cnn.LossAndGradients(x, t, spec) == doctest::Approx(expected).epsilon(1e-6));
    // At zero error everywhere the loss is sqrt(eps) and every gradient exactly 0, not NaN.
    CHECK(cnn.LossAndGradients(x, y, spec) == doctest::Approx(std::sqrt(kAdeEps)).epsilon(1e-9));
    for (const ParamView& g : cnn.Gradients()) {
      for (size_t i = 0; i < g.size; ++i) CHECK(g.data[i] == 0.0f);
    }
    // Non-positive or non-finite scales are refused.
    CHECK_THROWS_AS(cnn.Loss(x, t, Ade(0.0f, 1.0f)), std::runtime_error);
    CHECK_THROWS_AS(cnn.LossAndGradients(x, t, Ade(1.0f, std::nanf(""))), std::runtime_error);
  }

  TEST_CASE("max pool sends the gradient to the first maximum on ties") {
    // One conv filter with zero weights: every time step outputs the bias, so all tie.
    Cnn cnn(SmallConfig({1}, 1, {}, 4, 1), 3);
    std::vector<ParamView> params = cnn.Parameters();
    REQUIRE(params[0].name == "conv0.weight");
    params[0].data[0] = 0.0f;
    params[0].data[1] = 0.0f;
    params[1].data[0] = 0.5f;
    Matrix x(1, 8);
    x << 1, 2, 3, 4, 5, 6, 7, 8;  // (x_t, y_t) differ at every step
    Matrix y(1, 2);
    y << 0.25f, -1.0f;
    cnn.LossAndGradients(x, y);
    const float* hw = params[2].data;  // head.weight [2][1]
    const float* hb = params[3].data;
    double d_pool = 0;
    for (int o = 0; o < 2; ++o) {
      const double out = hw[o] * 0.5 + hb[o];
      d_pool += 2.0 * (out - y(0, o)) / 2.0 * hw[o];
    }
    const std::vector<ParamView> grads = cnn.Gradients();
    CHECK(grads[0].data[0] == doctest::Approx(d_pool * x(0, 0)).epsilon(1e-6));
    CHECK(grads[0].data[1] == doctest::Approx(d_pool * x(0, 1)).epsilon(1e-6));
    CHECK(grads[1].data[0] == doctest::Approx(d_pool).epsilon(1e-6));
  }
}

TEST_SUITE("nn.forward") {
  void CheckForward(const CnnConfig& config, uint64_t seed, Eigen::Index batch) {
    Cnn cnn(config, seed);
    const Matrix x = RandomMatrix(batch, 2 * config.input_steps, seed + 7, 3.0f);
    const Matrix y = cnn.Forward(x);
    REQUIRE(y.rows() == batch);
    REQUIRE(y.cols() == 2 * config.output_steps);
    const auto ref = RefForward(MakeRef(cnn), x);
    double max_err = 0, max_ref = 0;
    for (Eigen::Index r = 0; r < batch; ++r) {
      for (Eigen::Index j = 0; j < y.cols(); ++j) {
        max_ref = std::max(max_ref, std::abs(ref[r][j]));
        max_err = std::max(max_err, std::abs(ref[r][j] - y(r, j)));
      }
    }
    INFO("max |float - double| = " << max_err << ", max |output| = " << max_ref);
    CHECK(max_ref > 0);
    CHECK(max_err <= 1e-5 * max_ref + 1e-6);
  }

  TEST_CASE("Forward of the paper's model matches the double-precision reference") {
    CheckForward(CnnConfig{}, 1, 2);
  }
  TEST_CASE("Forward matches the reference for other kernels, activations and heads") {
    SUBCASE("kernel 1") { CheckForward(SmallConfig({8, 16}, 1, {8}, 25, 25), 2, 3); }
    SUBCASE("kernel 4") { CheckForward(SmallConfig({8, 16}, 4, {8}, 25, 25), 3, 3); }
    SUBCASE("kernel 7, relu") {
      CheckForward(SmallConfig({8, 16, 32}, 7, {16, 8}, 25, 5, Activation::kRelu), 4, 3);
    }
    SUBCASE("kernel longer than the sequence") {
      CheckForward(SmallConfig({8, 4}, 9, {8}, 3, 1), 5, 3);
    }
    SUBCASE("flatten, relu") { CheckForward(SmallConfig({8, 16}, 3, {8}, 25, 25, Activation::kRelu, Pool::kFlatten), 6, 3); }
    SUBCASE("flatten without conv layers") { CheckForward(SmallConfig({}, 3, {16}, 25, 25, Activation::kRelu, Pool::kFlatten), 7, 3); }
  }
  TEST_CASE("flatten feeds the dense layer [T][C] time-major: weight column t*C + c reads step t, channel c") {
    // One conv filter of kernel 1 passing y through (c = 0 only), then the head reading one column.
    Cnn cnn(SmallConfig({2}, 1, {}, 4, 1, Activation::kLinear, Pool::kFlatten), 1);
    std::vector<ParamView> p = cnn.Parameters();
    REQUIRE(p[2].name == "head.weight");
    REQUIRE(p[2].size == 2 * 4 * 2);  // [2 outputs][T*C = 4*2]
    std::fill(p[0].data, p[0].data + p[0].size, 0.0f);
    p[0].data[0 * 2 + 1] = 1.0f;  // filter 0 = y;  conv0.weight [out][k][in]
    p[0].data[1 * 2 + 0] = 1.0f;  // filter 1 = x
    std::fill(p[1].data, p[1].data + p[1].size, 0.0f);
    std::fill(p[2].data, p[2].data + p[2].size, 0.0f);
    std::fill(p[3].data, p[3].data + p[3].size, 0.0f);
    p[2].data[0 * 8 + 2 * 2 + 0] = 1.0f;  // output 0 <- t = 2, c = 0 (y at step 2)
    p[2].data[1 * 8 + 3 * 2 + 1] = 1.0f;  // output 1 <- t = 3, c = 1 (x at step 3)
    Matrix x(1, 8);
    x << 10, 11, 20, 21, 30, 31, 40, 41;  // (x_t, y_t)
    const Matrix y = cnn.Forward(x);
    CHECK(y(0, 0) == 31.0f);
    CHECK(y(0, 1) == 40.0f);
  }
  TEST_CASE("Forward of a large batch equals Forward of each window alone") {
    // More rows than Forward's internal chunk, and a ragged last chunk.
    const CnnConfig config = SmallConfig({6, 8}, 3, {5}, 10, 4);
    Cnn cnn(config, 9);
    const Matrix x = RandomMatrix(600, 20, 10);
    const Matrix y = cnn.Forward(x);
    double max_err = 0;
    for (Eigen::Index r = 0; r < x.rows(); r += 37) {
      const Matrix one = cnn.Forward(x.row(r));
      max_err = std::max(max_err, static_cast<double>((one.row(0) - y.row(r)).cwiseAbs().maxCoeff()));
    }
    CHECK(max_err <= 1e-5);
  }
  TEST_CASE("Forward, Loss and LossAndGradients reject inputs of the wrong shape") {
    Cnn cnn(SmallConfig({4}, 3, {4}, 5, 2), 1);
    CHECK_THROWS_AS(cnn.Forward(Matrix::Zero(2, 9)), std::runtime_error);
    CHECK_THROWS_AS(cnn.LossAndGradients(Matrix::Zero(2, 10), Matrix::Zero(2, 3)),
                    std::runtime_error);
    CHECK_THROWS_AS(cnn.LossAndGradients(Matrix::Zero(2, 10), Matrix::Zero(3, 4)),
                    std::runtime_error);
    CHECK_THROWS_AS(cnn.LossAndGradients(Matrix::Zero(0, 10), Matrix::Zero(0, 4)),
                    std::runtime_error);
    CHECK_THROWS_AS(cnn.Loss(Matrix::Zero(2, 10), Matrix::Zero(1, 4)), std::runtime_error);
  }
  TEST_CASE("an invalid config is rejected with a message") {
    CHECK_THROWS_AS(Cnn(SmallConfig({}, 3, {4}, 5, 2), 1), std::runtime_error);  // max pool needs a conv layer
    CHECK_NOTHROW(Cnn(SmallConfig({}, 3, {4}, 5, 2, Activation::kLinear, Pool::kFlatten), 1));
    CHECK_THROWS_AS(Cnn(SmallConfig({4096}, 3, {4}, 25, 2, Activation::kLinear, Pool::kFlatten), 1),
                    std::runtime_error);  // flatten width 25 * 4096 > 65536
    CHECK_THROWS_AS(Cnn(SmallConfig({4}, 0, {4}, 5, 2), 1), std::runtime_error);
    CHECK_THROWS_AS(Cnn(SmallConfig({4, 0}, 3, {4}, 5, 2), 1), std::runtime_error);
    CHECK_THROWS_AS(Cnn(SmallConfig({4}, 3, {0}, 5, 2), 1), std::runtime_error);
    CHECK_THROWS_AS(Cnn(SmallConfig({4}, 3, {4}, 0, 2), 1), std::runtime_error);
    CHECK_THROWS_AS(Cnn(SmallConfig({4}, 3, {4}, 5, 0), 1), std::runtime_error);
  }
  TEST_CASE("Loss and LossAndGradients both return the mean over batch, steps and coordinates") {
    Cnn cnn(SmallConfig({4, 5}, 3, {6}, 8, 3), 5);
    const Matrix x = RandomMatrix(4, 16, 1);
    const Matrix t = RandomMatrix(4, 6, 2);
    const Matrix y = cnn.Forward(x);
    double sum = 0;
    for (Eigen::Index i = 0; i < y.size(); ++i) {
      sum += std::pow(static_cast<double>(y.data()[i]) - t.data()[i], 2);
    }
    CHECK(cnn.Loss(x, t) == doctest::Approx(sum / 24.0).epsilon(1e-6));
    CHECK(cnn.LossAndGradients(x, t) == doctest::Approx(sum / 24.0).epsilon(1e-6));
  }
  TEST_CASE("two threads give the same forward and gradients as one, to float rounding") {
    const CnnConfig config = SmallConfig({16, 64, 128}, 3, {32}, 25, 25);
    Cnn a(config, 4);
    a.set_num_threads(1);
    Cnn b(config, 4);
    b.set_num_threads(2);
    CHECK(a.num_threads() == 1);
    CHECK(b.num_threads() == 2);
    const Matrix x = RandomMatrix(32, 50, 1);
    const Matrix t = RandomMatrix(32, 50, 2);
    CHECK((a.Forward(x) - b.Forward(x)).cwiseAbs().maxCoeff() <= 1e-5f);
    a.LossAndGradients(x, t);
    b.LossAndGradients(x, t);
    const auto ga = a.Gradients();
    const auto gb = b.Gradients();
    for (size_t i = 0; i < ga.size(); ++i) {
      Eigen::Map<const Eigen::VectorXf> va(ga[i].data, ga[i].size), vb(gb[i].data, gb[i].size);
      INFO(ga[i].name);
      CHECK((va - vb).cwiseAbs().maxCoeff() <= 1e-5f * (va.cwiseAbs().maxCoeff() + 1e-6f));
    }
  }
}

TEST_SUITE("nn.adam") {
  TEST_CASE("the first Adam step moves each parameter by lr against the sign of its gradient") {
    // Bias-corrected m = g and v = g^2 after one step: p1 = p0 - lr * g / (|g| + eps).
    Cnn cnn(SmallConfig({3, 4}, 3, {5}, 6, 2), 7);
    const Matrix x = RandomMatrix(3, 12, 1);
    const Matrix t = RandomMatrix(3, 4, 2);
    std::vector<float> p0;
    for (const ParamView& p : cnn.Parameters()) p0.insert(p0.end(), p.data, p.data + p.size);
    AdamOptions adam;
    adam.lr = 0.01f;
    const float loss = cnn.TrainStep(x, t, adam);
    CHECK(cnn.adam_steps() == 1);
    std::vector<float> g, p1;
    for (const ParamView& v : cnn.Gradients()) g.insert(g.end(), v.data, v.data + v.size);
    for (const ParamView& v : cnn.Parameters()) p1.insert(p1.end(), v.data, v.data + v.size);
    int moved = 0;
    for (size_t i = 0; i < p0.size(); ++i) {
      const double expected = p0[i] - 0.01 * g[i] / (std::abs(static_cast<double>(g[i])) + 1e-8);
      CHECK(p1[i] == doctest::Approx(expected).epsilon(1e-6));
      if (std::abs(g[i]) > 1e-6f) moved += std::abs(std::abs(p1[i] - p0[i]) - 0.01f) < 1e-5f;
    }
    CHECK(moved > static_cast<int>(p0.size()) / 2);
    Cnn fresh(SmallConfig({3, 4}, 3, {5}, 6, 2), 7);
    CHECK(loss == doctest::Approx(fresh.Loss(x, t)).epsilon(1e-6));
  }

  TEST_CASE("with weight decay the first step is AdamW's: shrink by lr times the decay, then the Adam step") {
    Cnn cnn(SmallConfig({3, 4}, 3, {5}, 6, 2), 9);
    const Matrix x = RandomMatrix(3, 12, 5);
    const Matrix t = RandomMatrix(3, 4, 6);
    std::vector<float> p0;
    for (const ParamView& p : cnn.Parameters()) p0.insert(p0.end(), p.data, p.data + p.size);
    AdamOptions adam;
    adam.lr = 0.01f;
    adam.weight_decay = 0.5f;
    cnn.TrainStep(x, t, adam);
    std::vector<float> g, p1;
    for (const ParamView& v : cnn.Gradients()) g.insert(g.end(), v.data, v.data + v.size);
    for (const ParamView& v : cnn.Parameters()) p1.insert(p1.end(), v.data, v.data + v.size);
    for (size_t i = 0; i < p0.size(); ++i) {
      const double expected = p0[i] * (1 - 0.01 * 0.5) - 0.01 * g[i] / (std::abs(static_cast<double>(g[i])) + 1e-8);
      CHECK(p1[i] == doctest::Approx(expected).epsilon(1e-5));
    }
  }

  TEST_CASE("four Adam steps match a double-precision torch.optim.Adam reference") {
    Cnn cnn(SmallConfig({3, 4}, 3, {5}, 6, 2), 8);
    const Matrix x = RandomMatrix(3, 12, 3);
    const Matrix t = RandomMatrix(3, 4, 4);
    AdamOptions adam;
    adam.lr = 3e-3f;
    adam.beta1 = 0.8f;
    adam.beta2 = 0.99f;
    adam.eps = 1e-6f;
    std::vector<double> p, m, v;
    for (const ParamView& view : cnn.Parameters()) p.insert(p.end(), view.data, view.data + view.size);
    m.assign(p.size(), 0.0);
    v.assign(p.size(), 0.0);
    for (int step = 1; step <= 4; ++step) {
      cnn.LossAndGradients(x, t);
      std::vector<double> g;
      for (const ParamView& view : cnn.Gradients()) g.insert(g.end(), view.data, view.data + view.size);
      cnn.AdamUpdate(adam);
      // torch/optim/adam.py, _single_tensor_adam, in double.
      const double b1 = adam.beta1, b2 = adam.beta2;
      const double bc1 = 1 - std::pow(b1, step), bc2 = 1 - std::pow(b2, step);
      for (size_t i = 0; i < p.size(); ++i) {
        m[i] = b1 * m[i] + (1 - b1) * g[i];
        v[i] = b2 * v[i] + (1 - b2) * g[i] * g[i];
        p[i] -= adam.lr / bc1 * m[i] / (std::sqrt(v[i]) / std::sqrt(bc2) + adam.eps);
      }
      std::vector<float> ours;
      for (const ParamView& view : cnn.Parameters()) ours.insert(ours.end(), view.data, view.data + view.size);
      double max_err = 0;
      for (size_t i = 0; i < p.size(); ++i) max_err = std::max(max_err, std::abs(ours[i] - p[i]));
      INFO("step " << step << ": max |ours - reference| = " << max_err);
      CHECK(max_err <= 1e-6);
    }
    CHECK(cnn.adam_steps() == 4);
  }

  TEST_CASE("TrainStep returns the loss before its step and fits a fixed batch") {
    Cnn cnn(SmallConfig({8, 8}, 3, {8}, 6, 2), 9);
    const Matrix x = RandomMatrix(6, 12, 5);
    const Matrix t = RandomMatrix(6, 4, 6);
    AdamOptions adam;
    adam.lr = 1e-2f;
    const double initial = cnn.Loss(x, t);
    float last = 0;
    for (int i = 0; i < 200; ++i) {
      const double before = cnn.Loss(x, t);
      last = cnn.TrainStep(x, t, adam);
      CHECK(last == doctest::Approx(before).epsilon(1e-5));
    }
    CHECK(cnn.Loss(x, t) < 0.5 * initial);
  }
}

}  // namespace
}  // namespace trajcast::nn
