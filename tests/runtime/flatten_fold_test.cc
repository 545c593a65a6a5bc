// Schema 1.6 folding of the linear Flatten form (toolchain/export/fold.h): a linear
// Conv1D* -> Flatten -> Dense* network becomes Flatten -> ONE Dense, and an ensemble of such members
// one network set; folded vs layer form vs the double reference, through the runtime.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "tests/support/model_fixtures.h"
#include "toolchain/export/fold.h"
#include "trajcast/forecaster.h"

namespace {

using trajcast::Forecaster;
using trajcast::Status;
using trajcast::Strategy;
using trajcast::exporter::CanFold;
using trajcast::exporter::FoldModel;
using trajcast::formats::Activation;
using trajcast::formats::LayerKind;
using trajcast::formats::ModelSpec;
using trajcast::testing::AlignedBytes;
using trajcast::testing::Arena;
using trajcast::testing::SmallModel;
using trajcast::testing::SmallModelOptions;

ModelSpec Linear(Strategy s, uint32_t seed, std::vector<uint32_t> filters = {4, 6}) {
  SmallModelOptions o;
  o.strategy = s;
  o.seed = seed;
  o.filters = std::move(filters);
  o.pool = LayerKind::kFlatten;
  o.activation = Activation::kLinear;
  o.dense = {9};
  return SmallModel(o);
}

ModelSpec Ensemble(Strategy s, uint32_t k) {
  ModelSpec e = Linear(s, 100);
  for (uint32_t m = 1; m < k; ++m) {
    const ModelSpec one = Linear(s, 100 + 7 * m);
    e.networks.insert(e.networks.end(), one.networks.begin(), one.networks.end());
  }
  e.ensemble_size = k;
  return e;
}

std::vector<double> Past(uint32_t alpha) {
  std::vector<double> p;
  for (uint32_t t = 0; t < alpha; ++t) {
    p.push_back(420.0 + 3.1 * t + 0.08 * t * t);
    p.push_back(250.0 - 1.7 * t);
  }
  return p;
}

std::vector<float> RunRuntime(const ModelSpec& spec) {
  const AlignedBytes model(trajcast::formats::BuildModelFile(spec));
  size_t need = 0;
  REQUIRE(Forecaster::RequiredArenaBytes(model.data(), model.size, 1, &need) == Status::kOk);
  Arena arena(need);
  Forecaster f;
  REQUIRE(f.Init(model.data(), model.size, arena.data(), need, 1) == Status::kOk);
  const auto p = Past(spec.alpha);
  for (uint32_t t = 0; t < spec.alpha; ++t) REQUIRE(f.Observe(1, t, float(p[2 * t]), float(p[2 * t + 1])) == Status::kOk);
  std::vector<float> out(2 * (spec.beta - spec.alpha));
  REQUIRE(f.Forecast(1, out.data(), out.size()) == Status::kOk);
  return out;
}

double MaxRelError(const std::vector<float>& got, const std::vector<double>& expect) {
  double worst = 0;
  for (size_t i = 0; i < expect.size(); ++i) {
    worst = std::max(worst, std::abs(double(got[i]) - expect[i]) / std::max(1.0, std::abs(expect[i])));
  }
  return worst;
}

}  // namespace

TEST_SUITE("runtime.flatten_fold") {
  TEST_CASE("a linear conv -> flatten -> dense stack folds to one matrix: folded = layer form = double reference") {
    for (Strategy s : {Strategy::kJoint, Strategy::kIndependent, Strategy::kIterative}) {
      for (auto filters : {std::vector<uint32_t>{4, 6}, std::vector<uint32_t>{}}) {
        CAPTURE(int(s));
        CAPTURE(filters.size());
        const ModelSpec spec = Linear(s, 3, filters);
        REQUIRE(CanFold(spec));
        const ModelSpec folded = FoldModel(spec);
        REQUIRE(folded.networks.size() == spec.networks.size());
        for (const auto& n : folded.networks) {
          REQUIRE(n.layers.size() == 2u);
          CHECK(n.layers[0].kind == LayerKind::kFlatten);
          CHECK(n.layers[1].kind == LayerKind::kDense);
          CHECK(n.layers[1].in == spec.alpha * 2);
          CHECK(n.layers[1].out == 2 * n.output_steps);
        }
        const auto expect = trajcast::testing::RefForecast(spec, Past(spec.alpha));  // the layers, in double
        CHECK(MaxRelError(RunRuntime(spec), expect) < 2e-5);
        CHECK(MaxRelError(RunRuntime(folded), expect) < 2e-5);
      }
    }
  }

  TEST_CASE("a ReLU flatten network does not fold, and fp16 folds store the one matrix in binary16") {
    SmallModelOptions o;
    o.pool = LayerKind::kFlatten;
    const ModelSpec relu = SmallModel(o);
    CHECK_FALSE(CanFold(relu));
    CHECK(FoldModel(relu).networks[0].layers.size() == relu.networks[0].layers.size());
    const ModelSpec spec = Linear(Strategy::kJoint, 5);
    trajcast::exporter::FoldOptions half;
    half.weights = trajcast::formats::WeightType::kFloat16;
    const ModelSpec folded = FoldModel(spec, half);
    CHECK(folded.networks[0].layers[1].weight_type == trajcast::formats::WeightType::kFloat16);
    CHECK(MaxRelError(RunRuntime(folded), trajcast::testing::RefForecast(spec, Past(spec.alpha))) < 2e-3);
  }

  TEST_CASE("an ensemble of linear flatten members collapses to one network set, the exact mean") {
    for (Strategy s : {Strategy::kJoint, Strategy::kIndependent}) {
      CAPTURE(int(s));
      const ModelSpec e = Ensemble(s, 4);
      const ModelSpec folded = FoldModel(e);
      CHECK(folded.ensemble_size == 1u);
      CHECK(folded.networks.size() == e.networks.size() / 4);
      const auto expect = trajcast::testing::RefEnsembleForecast(e, Past(e.alpha));  // members' mean, double
      CHECK(MaxRelError(RunRuntime(e), expect) < 2e-5);
      CHECK(MaxRelError(RunRuntime(folded), expect) < 2e-5);
    }
    // The iterative rollout is not linear in the members: kept as an ensemble, each member folded.
    const ModelSpec it = Ensemble(Strategy::kIterative, 3);
    const ModelSpec folded = FoldModel(it);
    CHECK(folded.ensemble_size == 3u);
    CHECK(folded.networks.size() == 3u);
    CHECK(folded.networks[1].layers.size() == 2u);
    const auto expect = trajcast::testing::RefEnsembleForecast(it, Past(it.alpha));
    CHECK(MaxRelError(RunRuntime(folded), expect) < 2e-5);
  }
}
