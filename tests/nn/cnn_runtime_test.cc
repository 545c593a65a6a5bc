// Export round trip: Cnn::ToNetworkSpec -> formats::BuildModelFile -> trajcast::Forecaster gives
// the forecasts of Cnn::Forward on the same window.
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <vector>

#include "formats/model_file.h"
#include "tests/support/model_fixtures.h"
#include "toolchain/nn/cnn.h"
#include "trajcast/forecaster.h"

namespace trajcast::nn {
namespace {

using trajcast::testing::AlignedBytes;
using trajcast::testing::Arena;

// A plausible past in pixels: drifting right and down with some curvature and noise.
Matrix Past(uint32_t steps, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.5f);
  Matrix x(1, 2 * steps);
  for (uint32_t t = 0; t < steps; ++t) {
    x(0, 2 * t) = 600.0f + 3.0f * static_cast<float>(t) + 0.05f * static_cast<float>(t * t) + noise(rng);
    x(0, 2 * t + 1) = 300.0f - 1.5f * static_cast<float>(t) + noise(rng);
  }
  return x;
}

// Runs the model file through the runtime for one vehicle observing `past`.
std::vector<float> RuntimeForecast(const formats::ModelSpec& spec, const Matrix& past) {
  const AlignedBytes model(formats::BuildModelFile(spec));
  size_t need = 0;
  REQUIRE(Forecaster::RequiredArenaBytes(model.data(), model.size, 1, &need) == Status::kOk);
  Arena arena(need);
  Forecaster f;
  REQUIRE(f.Init(model.data(), model.size, arena.data(), arena.size, 1) == Status::kOk);
  for (uint32_t t = 0; t < spec.alpha; ++t) {
    REQUIRE(f.Observe(3, 10 + t, past(0, 2 * t), past(0, 2 * t + 1)) == Status::kOk);
  }
  std::vector<float> out(2 * (spec.beta - spec.alpha));
  REQUIRE(f.Forecast(3, out.data(), out.size()) == Status::kOk);
  return out;
}

formats::ModelSpec Spec(uint32_t alpha, uint32_t horizon, Strategy strategy) {
  formats::ModelSpec spec;
  spec.alpha = alpha;
  spec.beta = alpha + horizon;
  spec.strategy = strategy;
  spec.provenance.method = "nn test";
  return spec;  // identity normalisation: the network sees pixels, as --config paper trains
}

void CheckClose(const std::vector<float>& runtime, const Matrix& expected) {
  REQUIRE(runtime.size() == static_cast<size_t>(expected.size()));
  double max_err = 0, max_abs = 0;
  for (size_t i = 0; i < runtime.size(); ++i) {
    max_err = std::max(max_err, std::abs(static_cast<double>(runtime[i]) - expected.data()[i]));
    max_abs = std::max(max_abs, std::abs(static_cast<double>(expected.data()[i])));
  }
  INFO("max |runtime - Forward| = " << max_err << ", max |Forward| = " << max_abs);
  CHECK(max_abs > 0);
  CHECK(max_err <= 1e-5 * std::max(1.0, max_abs));
}

TEST_SUITE("nn.export") {
  TEST_CASE("the runtime's joint forecast equals Forward for the paper's model") {
    Cnn cnn(CnnConfig{}, 5);
    formats::ModelSpec spec = Spec(25, 25, Strategy::kJoint);
    spec.networks.push_back(cnn.ToNetworkSpec(0));
    const Matrix past = Past(25, 1);
    CheckClose(RuntimeForecast(spec, past), cnn.Forward(past));
  }

  TEST_CASE("the runtime's forecast equals Forward with relu, an even kernel and a short window") {
    CnnConfig c;
    c.filters = {8, 16};
    c.kernel = 4;
    c.dense = {12};
    c.input_steps = 3;
    c.output_steps = 4;
    c.activation = Activation::kRelu;
    Cnn cnn(c, 6);
    formats::ModelSpec spec = Spec(3, 4, Strategy::kJoint);
    spec.networks.push_back(cnn.ToNetworkSpec(0));
    const Matrix past = Past(3, 2);
    CheckClose(RuntimeForecast(spec, past), cnn.Forward(past));
  }

  TEST_CASE("independent networks exported side by side tile the horizon as Forward predicts") {
    CnnConfig c;
    c.filters = {8, 16};
    c.dense = {8};
    c.input_steps = 10;
    c.output_steps = 2;
    Cnn first(c, 7);
    c.output_steps = 3;
    Cnn second(c, 8);
    formats::ModelSpec spec = Spec(10, 5, Strategy::kIndependent);
    spec.networks.push_back(first.ToNetworkSpec(0));
    spec.networks.push_back(second.ToNetworkSpec(2));
    const Matrix past = Past(10, 3);
    Matrix expected(1, 10);
    expected << first.Forward(past), second.Forward(past);
    CheckClose(RuntimeForecast(spec, past), expected);
  }
}

}  // namespace
}  // namespace trajcast::nn
