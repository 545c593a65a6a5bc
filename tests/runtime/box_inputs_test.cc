// Box inputs (schema 1.3, Model.input_features = [X, Y, BoxWidth, BoxHeight]): a random
// 4-channel network through the runtime on every compiled kernel path, in the layer form and
// folded (fp32 and fp16 kernels), against the float64 reference written from the schema's
// formulas (tests/support/model_fixtures.h); the Observe / ObserveBox contract; what Init
// refuses; the arena; the C API.
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "tests/support/model_fixtures.h"
#include "toolchain/export/fold.h"
#include "trajcast/forecaster.h"
#include "trajcast/trajcast.h"

namespace {

using trajcast::Forecaster;
using trajcast::KernelPath;
using trajcast::Status;
using trajcast::Strategy;
using trajcast::formats::BuildModelFile;
using trajcast::formats::InputFeature;
using trajcast::formats::ModelSpec;
using trajcast::formats::WeightLayout;
using trajcast::formats::WeightType;
using trajcast::testing::AlignedBytes;
using trajcast::testing::Arena;
using trajcast::testing::KernelPaths;
using trajcast::testing::RefForecast;
using trajcast::testing::SmallModel;
using trajcast::testing::SmallModelOptions;

struct Window {
  std::vector<double> xy, wh;  // [alpha][2] each
};

// A moving, growing box: positions and sizes that differ per step, so a channel mix-up shows.
Window RandomWindow(uint32_t alpha, std::mt19937& rng) {
  std::uniform_real_distribution<double> pos(100, 1100), vel(-6, 6), size(20, 200), grow(-1.5, 1.5);
  Window w;
  const double x0 = pos(rng), y0 = pos(rng) * 0.4, vx = vel(rng), vy = vel(rng) * 0.3;
  const double w0 = size(rng), h0 = size(rng) * 0.7, gw = grow(rng), gh = grow(rng);
  for (uint32_t t = 0; t < alpha; ++t) {
    w.xy.push_back(x0 + vx * t + 0.04 * t * t);
    w.xy.push_back(y0 + vy * t);
    w.wh.push_back(w0 + gw * t);
    w.wh.push_back(h0 + gh * t);
  }
  return w;
}

struct Rig {
  AlignedBytes model;
  Arena arena;
  Forecaster f;
  Status init = Status::kOk;
  size_t need = 0;
  Rig(const ModelSpec& spec, uint32_t vehicles, KernelPath path = KernelPath::kAuto)
      : model(BuildModelFile(spec)), arena(Need(model, vehicles)) {
    need = Need(model, vehicles);
    init = f.Init(model.data(), model.size, arena.data(), arena.size, vehicles, path);
  }
  static size_t Need(const AlignedBytes& m, uint32_t vehicles) {
    size_t n = 0;
    REQUIRE(Forecaster::RequiredArenaBytes(m.data(), m.size, vehicles, &n) == Status::kOk);
    return n;
  }
  std::vector<float> Run(const Window& w, uint32_t id = 1) {
    const uint32_t alpha = f.info().alpha;
    f.Remove(id);
    for (uint32_t t = 0; t < alpha; ++t) {
      REQUIRE(f.ObserveBox(id, t, float(w.xy[2 * t]), float(w.xy[2 * t + 1]), float(w.wh[2 * t]),
                           float(w.wh[2 * t + 1])) == Status::kOk);
    }
    std::vector<float> out(2 * f.info().horizon);
    REQUIRE(f.Forecast(id, out.data(), out.size()) == Status::kOk);
    return out;
  }
};

double MaxRel(const std::vector<float>& got, const std::vector<double>& expect) {
  double worst = 0;
  for (size_t i = 0; i < expect.size(); ++i)
    worst = std::max(worst, std::abs(double(got[i]) - expect[i]) / std::max(1.0, std::abs(expect[i])));
  return worst;
}

ModelSpec BoxModel(Strategy strategy, trajcast::formats::Activation act, bool cv = false, uint32_t seed = 4) {
  SmallModelOptions o;
  o.strategy = strategy;
  o.alpha = 10;
  o.beta = 17;
  o.filters = {16, 32};
  o.dense = {8};
  o.activation = act;
  o.box_inputs = true;
  o.seed = seed;
  ModelSpec spec = SmallModel(o);
  if (cv) {
    spec.normalization.residual_base = trajcast::formats::ResidualBase::kConstantVelocity;
    spec.normalization.velocity_span = 2;
  }
  return spec;
}

}  // namespace

TEST_SUITE("runtime.box_inputs") {
  TEST_CASE("a 4-channel layer-form network matches the float64 reference on every kernel path") {
    std::mt19937 rng(11);
    for (Strategy strategy : {Strategy::kJoint, Strategy::kIndependent}) {
      for (bool cv : {false, true}) {
        const ModelSpec spec = BoxModel(strategy, trajcast::formats::Activation::kRelu, cv);
        ModelSpec blocked = spec;
        trajcast::exporter::PackConvLayers(&blocked, WeightLayout::kBlocked16);  // 16, 32 filters: blocked convs
        for (const ModelSpec* s : {&spec, static_cast<const ModelSpec*>(&blocked)}) {
          for (KernelPath path : KernelPaths()) {
            CAPTURE(Forecaster::KernelPathName(path));
            CAPTURE(cv);
            Rig rig(*s, 1, path);
            REQUIRE(rig.init == Status::kOk);
            CHECK(rig.f.info().input_channels == 4u);
            CHECK_FALSE(rig.f.info().folded);
            for (int i = 0; i < 4; ++i) {
              const Window w = RandomWindow(spec.alpha, rng);
              CHECK(MaxRel(rig.Run(w), RefForecast(spec, w.xy, w.wh)) < 2e-5);
            }
          }
        }
      }
    }
  }

  TEST_CASE("a folded 4-channel network (fp32 and fp16 kernels) matches the float64 reference of the layers") {
    std::mt19937 rng(12);
    const ModelSpec spec = BoxModel(Strategy::kJoint, trajcast::formats::Activation::kLinear, true);
    REQUIRE(trajcast::exporter::CanFold(spec));
    for (WeightType wt : {WeightType::kFloat32, WeightType::kFloat16}) {
      for (WeightLayout layout : {WeightLayout::kPlain, WeightLayout::kBlocked16}) {
        trajcast::exporter::FoldOptions fo;
        fo.weights = wt;
        fo.layout = layout;
        const ModelSpec folded = trajcast::exporter::FoldModel(spec, fo);
        REQUIRE(folded.networks[0].layers[0].in == 4u);
        CHECK(folded.input_features == spec.input_features);
        for (KernelPath path : KernelPaths()) {
          CAPTURE(Forecaster::KernelPathName(path));
          CAPTURE(int(wt));
          Rig rig(folded, 4, path);
          REQUIRE(rig.init == Status::kOk);
          CHECK(rig.f.info().folded);
          CHECK(rig.f.info().input_channels == 4u);
          for (int i = 0; i < 4; ++i) {
            const Window w = RandomWindow(spec.alpha, rng);
            const std::vector<float> got = rig.Run(w, uint32_t(i));
            // Against the schema's folded formula with the stored (fp16: decoded) weights, and
            // for fp32 against the unfolded layers too (the fold is exact up to float rounding).
            CHECK(MaxRel(got, RefForecast(folded, w.xy, w.wh)) < 2e-5);
            if (wt == WeightType::kFloat32) CHECK(MaxRel(got, RefForecast(spec, w.xy, w.wh)) < 2e-5);
          }
        }
      }
    }
  }

  TEST_CASE("the box changes the forecast: the network reads the w and h channels") {
    const ModelSpec spec = BoxModel(Strategy::kJoint, trajcast::formats::Activation::kRelu);
    Rig rig(spec, 1);
    REQUIRE(rig.init == Status::kOk);
    std::mt19937 rng(5);
    Window w = RandomWindow(spec.alpha, rng);
    const std::vector<float> a = rig.Run(w);
    for (double& v : w.wh) v *= 1.5;
    const std::vector<float> b = rig.Run(w);
    double diff = 0;
    for (size_t i = 0; i < a.size(); ++i) diff = std::max(diff, std::abs(double(a[i]) - b[i]));
    CHECK(diff > 1e-3);
    CHECK(MaxRel(b, RefForecast(spec, w.xy, w.wh)) < 2e-5);
  }

  TEST_CASE("Observe on a box model is refused with kBoxRequired, a bad box is refused, nothing is stored") {
    const ModelSpec spec = BoxModel(Strategy::kJoint, trajcast::formats::Activation::kRelu);
    Rig rig(spec, 2);
    REQUIRE(rig.init == Status::kOk);
    Forecaster& f = rig.f;
    CHECK(f.Observe(1, 0, 10.0f, 20.0f) == Status::kBoxRequired);
    CHECK(f.vehicle_count() == 0u);
    const float nan = std::nanf(""), inf = INFINITY;
    for (float bad : {nan, inf, -inf, -1.0f}) {
      CHECK(f.ObserveBox(1, 0, 10.0f, 20.0f, bad, 5.0f) == Status::kNonFiniteInput);
      CHECK(f.ObserveBox(1, 0, 10.0f, 20.0f, 5.0f, bad) == Status::kNonFiniteInput);
    }
    CHECK(f.ObserveBox(1, 0, nan, 20.0f, 5.0f, 5.0f) == Status::kNonFiniteInput);
    CHECK(f.vehicle_count() == 0u);
    // A zero size is a measurement (a box one pixel thin rounds to it), accepted.
    CHECK(f.ObserveBox(1, 0, 10.0f, 20.0f, 0.0f, 0.0f) == Status::kOk);
    CHECK(f.vehicle_count() == 1u);
    // The refused observation of a known vehicle leaves its history as it was: the forecast
    // after refusals equals the one without them.
    std::mt19937 rng(6);
    const Window w = RandomWindow(spec.alpha, rng);
    for (uint32_t t = 0; t < spec.alpha; ++t) {
      CHECK(f.ObserveBox(2, t, float(w.xy[2 * t]), float(w.xy[2 * t + 1]), float(w.wh[2 * t]), float(w.wh[2 * t + 1])) ==
            Status::kOk);
      CHECK(f.Observe(2, t + 1, 0.0f, 0.0f) == Status::kBoxRequired);
      CHECK(f.ObserveBox(2, t + 1, 0.0f, 0.0f, -3.0f, 1.0f) == Status::kNonFiniteInput);
    }
    std::vector<float> out(2 * f.info().horizon);
    REQUIRE(f.Forecast(2, out.data(), out.size()) == Status::kOk);
    CHECK(MaxRel(out, RefForecast(spec, w.xy, w.wh)) < 2e-5);
  }

  TEST_CASE("ObserveBox on a 2-channel model stores x, y only: the same forecast as Observe") {
    SmallModelOptions o;
    o.alpha = 8;
    o.beta = 12;
    const ModelSpec spec = SmallModel(o);
    Rig rig(spec, 2);
    REQUIRE(rig.init == Status::kOk);
    CHECK(rig.f.info().input_channels == 2u);
    std::mt19937 rng(7);
    const Window w = RandomWindow(spec.alpha, rng);
    for (uint32_t t = 0; t < spec.alpha; ++t) {
      REQUIRE(rig.f.Observe(1, t, float(w.xy[2 * t]), float(w.xy[2 * t + 1])) == Status::kOk);
      REQUIRE(rig.f.ObserveBox(2, t, float(w.xy[2 * t]), float(w.xy[2 * t + 1]), float(w.wh[2 * t]),
                               float(w.wh[2 * t + 1])) == Status::kOk);
    }
    CHECK(rig.f.ObserveBox(2, spec.alpha, 1.0f, 1.0f, -1.0f, 1.0f) == Status::kNonFiniteInput);
    std::vector<float> a(2 * rig.f.info().horizon), b(a.size());
    REQUIRE(rig.f.Forecast(1, a.data(), a.size()) == Status::kOk);
    REQUIRE(rig.f.Forecast(2, b.data(), b.size()) == Status::kOk);
    CHECK(a == b);
  }

  TEST_CASE("Init refuses input features it does not read, the iterative strategy with boxes, and mismatched statistics") {
    auto status = [](const ModelSpec& spec) {
      const AlignedBytes m(BuildModelFile(spec, 0));
      size_t need = 0;
      return Forecaster::RequiredArenaBytes(m.data(), m.size, 1, &need);
    };
    const ModelSpec good = BoxModel(Strategy::kJoint, trajcast::formats::Activation::kRelu);
    {
      ModelSpec s = good;  // [X, Y, BoxWidth]: not a supported list
      s.input_features.pop_back();
      CHECK(status(s) == Status::kModelBadShape);
    }
    {
      ModelSpec s = good;  // [Y, X, BoxWidth, BoxHeight]: the order matters
      std::swap(s.input_features[0], s.input_features[1]);
      CHECK(status(s) == Status::kModelBadShape);
    }
    {
      ModelSpec s = good;  // box statistics missing
      s.normalization.input_mean = {0.0f, 0.0f};
      CHECK(status(s) == Status::kModelBadShape);
    }
    {
      ModelSpec s = good;  // a zero box std
      s.normalization.input_std[3] = 0.0f;
      CHECK(status(s) == Status::kModelBadShape);
    }
    {
      ModelSpec s = good;  // 4 features but a 2-channel network
      SmallModelOptions o;
      o.alpha = good.alpha;
      o.beta = good.beta;
      s.networks = SmallModel(o).networks;
      CHECK(status(s) == Status::kModelBadShape);
    }
    {
      // The iterative rollout cannot produce boxes for the steps it appends.
      const ModelSpec s = BoxModel(Strategy::kIterative, trajcast::formats::Activation::kRelu);
      CHECK(status(s) == Status::kModelBadStrategy);
    }
    {
      ModelSpec s = good;  // explicit [X, Y] on a 2-channel model is the 1.2 form
      SmallModelOptions o;
      o.alpha = good.alpha;
      o.beta = good.beta;
      s = SmallModel(o);
      s.input_features = {InputFeature::kX, InputFeature::kY};
      CHECK(status(s) == Status::kModelArenaMismatch);  // verified (the forced scratch of 0 is wrong)
      Rig rig(s, 1);
      CHECK(rig.init == Status::kOk);
      CHECK(rig.f.info().input_channels == 2u);
    }
  }

  TEST_CASE("a runtime that ignores input_features (as 1.2 does) refuses a box model: input stats and conv width are 4") {
    // Schema 1.2 runtimes skip the unknown field; what they then see is this file without it.
    ModelSpec s = BoxModel(Strategy::kJoint, trajcast::formats::Activation::kRelu);
    s.input_features.clear();
    const AlignedBytes m(BuildModelFile(s, 0));
    size_t need = 0;
    CHECK(Forecaster::RequiredArenaBytes(m.data(), m.size, 1, &need) == Status::kModelBadShape);
    s.normalization.input_mean = {0.0f, 0.0f};  // even with 2-entry statistics the first conv takes 4
    s.normalization.input_std = {1.0f, 1.0f};
    const AlignedBytes m2(BuildModelFile(s, 0));
    CHECK(Forecaster::RequiredArenaBytes(m2.data(), m2.size, 1, &need) == Status::kModelBadShape);
  }

  TEST_CASE("the arena holds vehicles x alpha x 4 floats of history and a 4-channel window, planned == used") {
    const ModelSpec box = BoxModel(Strategy::kJoint, trajcast::formats::Activation::kRelu);
    for (uint32_t vehicles : {1u, 5u, 64u}) {
      Rig rig(box, vehicles);
      REQUIRE(rig.init == Status::kOk);
      CHECK(rig.f.arena_used_bytes() == rig.need);
      // One vehicle more adds its slot and its [alpha][4] floats of history (16-byte rounding aside).
      const size_t more = Rig::Need(rig.model, vehicles + 16) - rig.need;
      CHECK(more >= 16u * box.alpha * 4 * sizeof(float));
      Rig small(box, vehicles);
      CHECK(small.f.Init(small.model.data(), small.model.size, small.arena.data(), rig.need - 16, vehicles) ==
            Status::kArenaTooSmall);
    }
  }

  TEST_CASE("C API: tc_observe_box, input_channels in tc_model_info, TC_BOX_REQUIRED") {
    const ModelSpec spec = BoxModel(Strategy::kJoint, trajcast::formats::Activation::kRelu, true);
    const AlignedBytes m(BuildModelFile(spec));
    size_t need = 0;
    REQUIRE(tc_required_arena_bytes(m.data(), m.size, 2, &need) == TC_OK);
    Arena arena(need);
    tc_forecaster fc{};
    REQUIRE(tc_init(&fc, m.data(), m.size, arena.data(), need, 2) == TC_OK);
    tc_model_info info{};
    REQUIRE(tc_model_info_get(&fc, &info) == TC_OK);
    CHECK(info.input_channels == 4u);
    CHECK(tc_observe(&fc, 3, 0, 1.0f, 2.0f) == TC_BOX_REQUIRED);
    CHECK(std::string(tc_status_name(TC_BOX_REQUIRED)) == "box required");
    CHECK(tc_observe_box(&fc, 3, 0, 1.0f, 2.0f, -1.0f, 2.0f) == TC_NON_FINITE_INPUT);
    CHECK(tc_observe_box(nullptr, 3, 0, 1.0f, 2.0f, 1.0f, 2.0f) == TC_INVALID_ARGUMENT);
    CHECK(tc_vehicle_count(&fc) == 0u);
    std::mt19937 rng(8);
    const Window w = RandomWindow(spec.alpha, rng);
    for (uint32_t t = 0; t < spec.alpha; ++t) {
      REQUIRE(tc_observe_box(&fc, 3, t, float(w.xy[2 * t]), float(w.xy[2 * t + 1]), float(w.wh[2 * t]),
                             float(w.wh[2 * t + 1])) == TC_OK);
    }
    std::vector<float> out(2 * info.horizon);
    REQUIRE(tc_forecast(&fc, 3, out.data(), out.size()) == TC_OK);
    CHECK(MaxRel(out, RefForecast(spec, w.xy, w.wh)) < 2e-5);
  }
}
