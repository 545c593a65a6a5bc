// Schema 1.6 ensembles: K members in one file, the forecast the mean of theirs. Checked against
// K single-member files run separately by the runtime and averaged in double, and against the
// double reference; every forecast entry point and the C API agree; malformed ensembles refused;
// the plan (scratch, info, work) and no allocation.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "host/alloc_counter.h"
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
using trajcast::formats::LayerKind;
using trajcast::formats::ModelSpec;
using trajcast::testing::AlignedBytes;
using trajcast::testing::Arena;
using trajcast::testing::SmallModel;
using trajcast::testing::SmallModelOptions;

enum class Form { kLayers, kFolded, kFlatten };

// Member m of K: the fixture's model with seed 10 * (m + 1) (same shapes and normalisation).
ModelSpec Member(Strategy s, Form form, uint32_t m) {
  SmallModelOptions o;
  o.strategy = s;
  o.seed = 10 * (m + 1);
  if (form == Form::kFlatten) o.pool = LayerKind::kFlatten;
  if (form == Form::kFolded) o.activation = trajcast::formats::Activation::kLinear;
  const ModelSpec spec = SmallModel(o);
  return form == Form::kFolded ? trajcast::exporter::FoldModel(spec) : spec;
}

ModelSpec Ensemble(Strategy s, Form form, uint32_t k) {
  ModelSpec e = Member(s, form, 0);
  for (uint32_t m = 1; m < k; ++m) {
    const ModelSpec one = Member(s, form, m);
    e.networks.insert(e.networks.end(), one.networks.begin(), one.networks.end());
  }
  e.ensemble_size = k;
  return e;
}

std::vector<double> Past(uint32_t alpha, double x0, double y0) {
  std::vector<double> p;
  for (uint32_t t = 0; t < alpha; ++t) {
    p.push_back(x0 + 2.5 * t + 0.06 * t * t);
    p.push_back(y0 - 1.2 * t);
  }
  return p;
}

// A forecaster on its own arena, with `vehicles` vehicles observed (vehicle v: Past(.., 300 + 50 v, ..)).
struct Rig {
  AlignedBytes model;
  Arena arena;
  Forecaster f;
  Rig(const ModelSpec& spec, uint32_t vehicles, KernelPath path = KernelPath::kAuto)
      : model(BuildModelFile(spec)), arena(Need(model, vehicles)) {
    REQUIRE(f.Init(model.data(), model.size, arena.data(), arena.size, vehicles, path) == Status::kOk);
    for (uint32_t v = 0; v < vehicles; ++v) {
      const auto p = Past(spec.alpha, 300.0 + 50.0 * v, 200.0 + 7.0 * v);
      for (uint32_t t = 0; t < spec.alpha; ++t) REQUIRE(f.Observe(v, t, float(p[2 * t]), float(p[2 * t + 1])) == Status::kOk);
    }
  }
  static size_t Need(const AlignedBytes& m, uint32_t vehicles) {
    size_t n = 0;
    REQUIRE(Forecaster::RequiredArenaBytes(m.data(), m.size, vehicles, &n) == Status::kOk);
    return n;
  }
  std::vector<float> Forecast(uint32_t v) {
    std::vector<float> out(2 * f.info().horizon);
    REQUIRE(f.Forecast(v, out.data(), out.size()) == Status::kOk);
    return out;
  }
};

double MaxRelError(const float* got, const std::vector<double>& expect) {
  double worst = 0;
  for (size_t i = 0; i < expect.size(); ++i) {
    worst = std::max(worst, std::abs(double(got[i]) - expect[i]) / std::max(1.0, std::abs(expect[i])));
  }
  return worst;
}

Status InitStatus(const ModelSpec& spec) {
  const AlignedBytes model(BuildModelFile(spec, uint64_t{0}));
  Arena arena(1 << 20);
  Forecaster f;
  return f.Init(model.data(), model.size, arena.data(), arena.size, 2);
}

void CheckMean(Strategy s, Form form, uint32_t k, KernelPath path) {
  const ModelSpec spec = Ensemble(s, form, k);
  Rig rig(spec, 3, path);
  CHECK(rig.f.info().ensemble_size == k);
  CHECK(rig.f.info().num_networks == spec.networks.size());
  for (uint32_t v = 0; v < 3; ++v) {
    CAPTURE(v);
    const std::vector<float> got = rig.Forecast(v);
    // Each member as a file of its own through the runtime, averaged in double.
    std::vector<double> mean(got.size(), 0.0);
    for (uint32_t m = 0; m < k; ++m) {
      Rig one(Member(s, form, m), 3, path);
      const std::vector<float> y = one.Forecast(v);
      for (size_t i = 0; i < y.size(); ++i) mean[i] += double(y[i]) / k;
    }
    CHECK(MaxRelError(got.data(), mean) < 1e-6);  // float sums of K values in pixels
    const auto past = Past(spec.alpha, 300.0 + 50.0 * v, 200.0 + 7.0 * v);
    CHECK(MaxRelError(got.data(), trajcast::testing::RefEnsembleForecast(spec, past)) < 2e-5);
  }
}

}  // namespace

TEST_SUITE("runtime.ensemble") {
  TEST_CASE("the forecast is the mean of the members run alone, every strategy, form and kernel path") {
    for (KernelPath path : trajcast::testing::KernelPaths()) {
      for (Strategy s : {Strategy::kJoint, Strategy::kIndependent, Strategy::kIterative}) {
        for (Form form : {Form::kLayers, Form::kFolded, Form::kFlatten}) {
          CAPTURE(Forecaster::KernelPathName(path));
          CAPTURE(int(s));
          CAPTURE(int(form));
          CheckMean(s, form, 3, path);
        }
      }
    }
    CheckMean(Strategy::kJoint, Form::kLayers, 5, KernelPath::kAuto);
  }

  TEST_CASE("ForecastAll, ForecastSelected, ForecastNextReady and the C API give the Forecast bits") {
    for (Form form : {Form::kLayers, Form::kFolded}) {
      const ModelSpec spec = Ensemble(Strategy::kIndependent, form, 4);
      Rig rig(spec, 5);
      const size_t block = 2 * rig.f.info().horizon;
      std::vector<std::vector<float>> single;
      for (uint32_t v = 0; v < 5; ++v) single.push_back(rig.Forecast(v));
      std::vector<float> all(5 * block);
      trajcast::ForecastEntry entries[5];
      size_t n = 0;
      REQUIRE(rig.f.ForecastAll(entries, 5, all.data(), all.size(), &n) == Status::kOk);
      REQUIRE(n == 5u);
      for (size_t i = 0; i < n; ++i) {
        CHECK(std::equal(single[entries[i].vehicle_id].begin(), single[entries[i].vehicle_id].end(),
                         all.begin() + entries[i].output_offset));
      }
      const uint32_t ids[3] = {4, 0, 2};
      REQUIRE(rig.f.ForecastSelected(ids, 3, entries, 5, all.data(), all.size()) == Status::kOk);
      for (size_t i = 0; i < 3; ++i) {
        REQUIRE(entries[i].status == Status::kOk);
        CHECK(std::equal(single[ids[i]].begin(), single[ids[i]].end(), all.begin() + long(i * block)));
      }
      uint32_t cursor = 0, id = 0;
      Status fs = Status::kOk;
      std::vector<float> one(block);
      REQUIRE(rig.f.ForecastNextReady(&cursor, &id, one.data(), one.size(), &fs) == Status::kOk);
      CHECK(std::equal(one.begin(), one.end(), single[id].begin()));

      tc_forecaster fc{};
      Arena ca(rig.arena.size);
      REQUIRE(tc_init(&fc, rig.model.data(), rig.model.size, ca.data(), rig.arena.size, 5) == TC_OK);
      const auto p = Past(spec.alpha, 300.0, 200.0);
      for (uint32_t t = 0; t < spec.alpha; ++t) REQUIRE(tc_observe(&fc, 0, t, float(p[2 * t]), float(p[2 * t + 1])) == TC_OK);
      REQUIRE(tc_forecast(&fc, 0, one.data(), one.size()) == TC_OK);
      CHECK(std::equal(one.begin(), one.end(), single[0].begin()));
      tc_model_info info{};
      REQUIRE(tc_model_info_get(&fc, &info) == TC_OK);
      CHECK(info.ensemble_size == 4u);
      CHECK(info.num_networks == spec.networks.size());
    }
  }

  TEST_CASE("the plan: the scratch adds the sum, the work is K members', ensemble_size 0 means 1") {
    const ModelSpec one = Member(Strategy::kJoint, Form::kFolded, 0);
    const ModelSpec five = Ensemble(Strategy::kJoint, Form::kFolded, 5);
    const AlignedBytes a(BuildModelFile(one)), b(BuildModelFile(five));
    trajcast::ModelInfo ia, ib;
    REQUIRE(Forecaster::Verify(a.data(), a.size, 1, &ia) == Status::kOk);
    REQUIRE(Forecaster::Verify(b.data(), b.size, 1, &ib) == Status::kOk);
    CHECK(ia.ensemble_size == 1u);
    CHECK(ib.ensemble_size == 5u);
    CHECK(ib.batch_capacity == 16u);
    // 16 vehicles x (horizon 6 x 2 = 12 floats, 16-byte aligned: 12) floats of running sum.
    CHECK(ib.scratch_arena_bytes == ia.scratch_arena_bytes + 16 * 12 * sizeof(float));
    Rig ra(one, 1), rb(five, 1);
    ra.Forecast(0);
    rb.Forecast(0);
    CHECK(rb.f.last_work().multiply_adds == 5 * ra.f.last_work().multiply_adds);
    CHECK(rb.f.last_work().network_calls == 5 * ra.f.last_work().network_calls);
    // The same bits on every call: one summation order.
    const std::vector<float> first = rb.Forecast(0);
    for (int i = 0; i < 10; ++i) CHECK(rb.Forecast(0) == first);

    ModelSpec zero = one;
    zero.ensemble_size = 0;  // absent or 0: one member, the 1.5 plan
    const AlignedBytes z(BuildModelFile(zero));
    trajcast::ModelInfo iz;
    REQUIRE(Forecaster::Verify(z.data(), z.size, 1, &iz) == Status::kOk);
    CHECK(iz.ensemble_size == 1u);
    CHECK(iz.scratch_arena_bytes == ia.scratch_arena_bytes);
  }

  TEST_CASE("malformed ensembles are refused with their status") {
    ModelSpec e = Ensemble(Strategy::kIndependent, Form::kLayers, 3);  // 3 members of 3 networks (2, 2, 2 steps)
    REQUIRE(e.networks.size() == 9u);
    REQUIRE(InitStatus(e) == Status::kModelArenaMismatch);  // valid, unplanned
    ModelSpec odd = e;
    odd.ensemble_size = 2;  // 9 networks do not split into 2 members
    CHECK(InitStatus(odd) == Status::kModelBadStrategy);
    odd.ensemble_size = 10;  // more members than networks
    CHECK(InitStatus(odd) == Status::kModelBadStrategy);
    ModelSpec tiles = e;  // member 2 tiles the horizon 3 + 1 + 2 instead of 2 + 2 + 2
    tiles.networks[6] = Member(Strategy::kIndependent, Form::kLayers, 0).networks[0];
    SmallModelOptions o;
    o.strategy = Strategy::kIndependent;
    o.block = 3;
    const ModelSpec other = SmallModel(o);  // blocks of 3, 3
    tiles.networks[6] = other.networks[0];
    tiles.networks[7] = other.networks[1];
    tiles.networks[7].first_step = 3;
    tiles.networks.erase(tiles.networks.begin() + 8);
    tiles.networks.insert(tiles.networks.begin() + 8, e.networks[8]);  // 9 networks: [0,3) [3,6) [4,6)
    CHECK(InitStatus(tiles) == Status::kModelBadStrategy);
    ModelSpec big = Ensemble(Strategy::kJoint, Form::kFolded, 33);  // above kMaxEnsembleSize
    CHECK(InitStatus(big) == Status::kModelTooLarge);
    CHECK(InitStatus(Ensemble(Strategy::kJoint, Form::kFolded, trajcast::kMaxEnsembleSize)) ==
          Status::kModelArenaMismatch);
    // What a 1.5 runtime sees: the same networks without the field, one member. It refuses them
    // (the tiling check), for every strategy.
    for (Strategy s : {Strategy::kJoint, Strategy::kIndependent, Strategy::kIterative}) {
      ModelSpec old = Ensemble(s, Form::kLayers, 2);
      old.ensemble_size = 1;
      CHECK(InitStatus(old) == Status::kModelBadStrategy);
    }
    // The C API mirrors the status.
    const AlignedBytes bad(BuildModelFile(odd, uint64_t{0}));
    tc_model_info info{};
    CHECK(tc_verify(bad.data(), bad.size, 1, &info) == TC_MODEL_BAD_STRATEGY);
  }

  TEST_CASE("Init and forecasts of an ensemble allocate nothing") {
    for (Form form : {Form::kLayers, Form::kFolded, Form::kFlatten}) {
      const ModelSpec spec = Ensemble(Strategy::kIterative, form, 3);
      const AlignedBytes model(BuildModelFile(spec));
      size_t need = 0;
      REQUIRE(Forecaster::RequiredArenaBytes(model.data(), model.size, 4, &need) == Status::kOk);
      Arena arena(need);
      Forecaster f;
      std::vector<float> out(4 * 12);
      trajcast::ForecastEntry entries[4];
      trajcast::host::ScopedAllocationCount counter;
      REQUIRE(f.Init(model.data(), model.size, arena.data(), need, 4) == Status::kOk);
      size_t forecasts = 0;
      for (uint32_t frame = 0; frame < 200; ++frame) {
        for (uint32_t v = 0; v < 4; ++v) f.Observe(v, frame, float(frame + v), float(frame) * 0.5f);
        size_t n = 0;
        if (f.ForecastAll(entries, 4, out.data(), out.size(), &n) == Status::kOk) forecasts += n;
        const uint32_t due[2] = {frame % 4, (frame + 1) % 4};
        f.ForecastSelected(due, 2, entries, 4, out.data(), out.size());
      }
      CHECK(counter.count() == 0u);
      CHECK(forecasts > 500u);
    }
  }
}
