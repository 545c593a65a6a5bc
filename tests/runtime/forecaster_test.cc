// End-to-end forecasts against the double-precision reference, and the vehicle rules.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>

#include "tests/support/model_fixtures.h"
#include "trajcast/forecaster.h"

namespace {

using trajcast::Forecaster;
using trajcast::Status;
using trajcast::Strategy;
using trajcast::formats::BuildModelFile;
using trajcast::formats::ModelSpec;
using trajcast::testing::AlignedBytes;
using trajcast::testing::Arena;
using trajcast::testing::RefForecast;
using trajcast::testing::SmallModel;
using trajcast::testing::SmallModelOptions;

// A forecaster with its model bytes and arena kept alive beside it.
struct Rig {
  AlignedBytes model;
  Arena arena;
  Forecaster f;
  Rig(const ModelSpec& spec, uint32_t vehicles)
      : model(BuildModelFile(spec)), arena(Need(model, vehicles)) {
    REQUIRE(f.Init(model.data(), model.size, arena.data(), arena.size, vehicles) == Status::kOk);
  }
  static size_t Need(const AlignedBytes& m, uint32_t vehicles) {
    size_t n = 0;
    REQUIRE(Forecaster::RequiredArenaBytes(m.data(), m.size, vehicles, &n) == Status::kOk);
    return n;
  }
};

// A plausible past: a vehicle drifting right and down with a little curvature.
std::vector<double> Past(uint32_t alpha, double x0, double y0) {
  std::vector<double> p;
  for (uint32_t t = 0; t < alpha; ++t) {
    p.push_back(x0 + 3.0 * t + 0.05 * t * t);
    p.push_back(y0 - 1.5 * t);
  }
  return p;
}

// Relative tolerance of float inference against the double reference on these small models.
double MaxRelError(const std::vector<float>& got, const std::vector<double>& expect) {
  double worst = 0;
  for (size_t i = 0; i < expect.size(); ++i) {
    worst = std::max(worst, std::abs(double(got[i]) - expect[i]) / std::max(1.0, std::abs(expect[i])));
  }
  return worst;
}

void CheckStrategy(Strategy strategy, bool relative) {
  SmallModelOptions o;
  o.strategy = strategy;
  o.relative = relative;
  const ModelSpec spec = SmallModel(o);
  Rig rig(spec, 2);
  const auto past = Past(o.alpha, 600, 300);
  for (uint32_t t = 0; t < o.alpha; ++t) {
    REQUIRE(rig.f.Observe(7, 100 + t, float(past[2 * t]), float(past[2 * t + 1])) == Status::kOk);
  }
  std::vector<float> out(2 * (o.beta - o.alpha));
  REQUIRE(rig.f.Forecast(7, out.data(), out.size()) == Status::kOk);
  const auto expect = RefForecast(spec, past);
  CHECK(MaxRelError(out, expect) < 1e-5);
}

}  // namespace

TEST_SUITE("runtime.forecast") {
  TEST_CASE("the joint strategy equals the double reference within 1e-5 relative") {
    CheckStrategy(Strategy::kJoint, true);
    CheckStrategy(Strategy::kJoint, false);
  }
  TEST_CASE("the independent strategy equals the double reference within 1e-5 relative") {
    CheckStrategy(Strategy::kIndependent, true);
    CheckStrategy(Strategy::kIndependent, false);
  }
  TEST_CASE("the iterative strategy's rollout equals the double reference within 1e-5 relative") {
    CheckStrategy(Strategy::kIterative, true);
    CheckStrategy(Strategy::kIterative, false);
  }

  TEST_CASE("the paper's model forecasts like the reference and reports its arena and work") {
    const ModelSpec spec = trajcast::testing::PaperJointModel();
    Rig rig(spec, 3);
    const auto past = Past(25, 640, 360);
    for (uint32_t t = 0; t < 25; ++t) rig.f.Observe(1, t, float(past[2 * t]), float(past[2 * t + 1]));
    std::vector<float> out(50);
    REQUIRE(rig.f.Forecast(1, out.data(), out.size()) == Status::kOk);
    CHECK(MaxRelError(out, RefForecast(spec, past)) < 1e-4);
    MESSAGE("paper model: arena " << rig.f.arena_used_bytes() << " bytes for 3 vehicles, scratch "
                                  << rig.f.info().scratch_arena_bytes << " bytes, "
                                  << rig.f.last_work().multiply_adds << " multiply-adds, "
                                  << rig.f.last_work().kernel_calls << " kernel calls per forecast");
    // 52.7 M multiply-adds in NOTES.md counts padded taps; the runtime skips the zero padding.
    CHECK(rig.f.last_work().multiply_adds > 50'000'000u);
    CHECK(rig.f.last_work().kernel_calls == 12u);
  }

  TEST_CASE("a vehicle is ready after alpha consecutive observations, not before") {
    Rig rig(SmallModel(SmallModelOptions{}), 2);
    float out[64];
    CHECK(rig.f.Forecast(3, out, 64) == Status::kUnknownVehicle);
    for (uint32_t t = 0; t + 1 < 8; ++t) CHECK(rig.f.Observe(3, t, 1.0f * t, 2.0f) == Status::kOk);
    CHECK_FALSE(rig.f.IsReady(3));
    CHECK(rig.f.Forecast(3, out, 64) == Status::kTooFewObservations);
    CHECK(rig.f.Observe(3, 7, 7.0f, 2.0f) == Status::kOk);
    CHECK(rig.f.IsReady(3));
    CHECK(rig.f.Forecast(3, out, 64) == Status::kOk);
    CHECK(rig.f.Forecast(3, out, 11) == Status::kOutputTooSmall);
  }

  TEST_CASE("the ring buffer keeps the last alpha observations, oldest first") {
    const ModelSpec spec = SmallModel(SmallModelOptions{});
    Rig rig(spec, 1);
    std::vector<double> all;
    for (uint32_t t = 0; t < 30; ++t) {  // wraps the ring several times
      all.push_back(10.0 * t);
      all.push_back(5.0 + t);
      rig.f.Observe(1, t, float(all[2 * t]), float(all[2 * t + 1]));
    }
    std::vector<float> out(12);
    REQUIRE(rig.f.Forecast(1, out.data(), out.size()) == Status::kOk);
    const std::vector<double> last(all.end() - 16, all.end());
    CHECK(MaxRelError(out, RefForecast(spec, last)) < 1e-5);
  }

  TEST_CASE("a NaN or infinite observation is refused and not stored") {
    Rig rig(SmallModel(SmallModelOptions{}), 1);
    CHECK(rig.f.Observe(1, 0, std::numeric_limits<float>::quiet_NaN(), 0) == Status::kNonFiniteInput);
    CHECK(rig.f.Observe(1, 0, 0, std::numeric_limits<float>::infinity()) == Status::kNonFiniteInput);
    CHECK(rig.f.vehicle_count() == 0u);
  }

  TEST_CASE("out-of-order and repeated frames are refused, a gap restarts the history") {
    Rig rig(SmallModel(SmallModelOptions{}), 1);
    for (uint32_t t = 0; t < 8; ++t) rig.f.Observe(1, t, 1, 1);
    CHECK(rig.f.IsReady(1));
    CHECK(rig.f.Observe(1, 7, 1, 1) == Status::kOutOfOrderFrame);
    CHECK(rig.f.Observe(1, 3, 1, 1) == Status::kOutOfOrderFrame);
    CHECK(rig.f.IsReady(1));
    CHECK(rig.f.Observe(1, 10, 1, 1) == Status::kOk);  // frames 8 and 9 missing
    CHECK_FALSE(rig.f.IsReady(1));
    float out[12];
    CHECK(rig.f.Forecast(1, out, 12) == Status::kTooFewObservations);
  }

  TEST_CASE("capacity: a vehicle beyond max_vehicles is refused until a slot is freed") {
    Rig rig(SmallModel(SmallModelOptions{}), 2);
    CHECK(rig.f.Observe(1, 0, 1, 1) == Status::kOk);
    CHECK(rig.f.Observe(2, 0, 1, 1) == Status::kOk);
    CHECK(rig.f.Observe(3, 0, 1, 1) == Status::kCapacityFull);
    CHECK(rig.f.Remove(1) == Status::kOk);
    CHECK(rig.f.Remove(1) == Status::kUnknownVehicle);
    CHECK(rig.f.Observe(3, 0, 1, 1) == Status::kOk);
    CHECK(rig.f.vehicle_count() == 2u);
  }

  TEST_CASE("EvictStale frees vehicles not seen for more than max_age frames") {
    Rig rig(SmallModel(SmallModelOptions{}), 3);
    rig.f.Observe(1, 10, 1, 1);
    rig.f.Observe(2, 15, 1, 1);
    rig.f.Observe(3, 20, 1, 1);
    uint32_t evicted = 99;
    CHECK(rig.f.EvictStale(20, 5, &evicted) == Status::kOk);
    CHECK(evicted == 1u);  // vehicle 1 (age 10); vehicle 2 has age 5, kept
    CHECK(rig.f.vehicle_count() == 2u);
    CHECK(rig.f.Forecast(1, nullptr, 0) != Status::kOk);
  }

  TEST_CASE("ForecastAll forecasts every ready vehicle exactly as Forecast does") {
    SmallModelOptions o;
    o.strategy = Strategy::kIndependent;
    Rig rig(SmallModel(o), 4);
    for (uint32_t t = 0; t < 8; ++t) {
      rig.f.Observe(10, t, 100.0f + t, 50.0f);
      rig.f.Observe(20, t, 300.0f - 2.0f * t, 80.0f + t);
      if (t > 3) rig.f.Observe(30, t, 5.0f, 5.0f);  // not ready
    }
    CHECK(rig.f.ready_count() == 2u);
    trajcast::ForecastEntry entries[4];
    std::vector<float> out(4 * 12);
    size_t count = 0;
    CHECK(rig.f.ForecastAll(entries, 1, out.data(), out.size(), &count) == Status::kOutputTooSmall);
    REQUIRE(rig.f.ForecastAll(entries, 4, out.data(), out.size(), &count) == Status::kOk);
    REQUIRE(count == 2u);
    const uint64_t batch_macs = rig.f.last_work().multiply_adds;
    for (size_t i = 0; i < count; ++i) {
      CHECK(entries[i].status == Status::kOk);
      std::vector<float> single(12);
      REQUIRE(rig.f.Forecast(entries[i].vehicle_id, single.data(), 12) == Status::kOk);
      for (size_t k = 0; k < 12; ++k) CHECK(out[entries[i].output_offset + k] == single[k]);
    }
    CHECK(batch_macs == 2 * rig.f.last_work().multiply_adds);
  }

  TEST_CASE("the work counter is the same for any input values of the same model") {
    for (Strategy s : {Strategy::kJoint, Strategy::kIndependent, Strategy::kIterative}) {
      SmallModelOptions o;
      o.strategy = s;
      Rig rig(SmallModel(o), 1);
      std::mt19937 rng(5);
      std::uniform_real_distribution<float> u(-2000.0f, 2000.0f);
      trajcast::Work first;
      for (int trial = 0; trial < 20; ++trial) {
        rig.f.Remove(1);
        for (uint32_t t = 0; t < 8; ++t) rig.f.Observe(1, t, u(rng), u(rng));
        float out[12];
        REQUIRE(rig.f.Forecast(1, out, 12) == Status::kOk);
        const trajcast::Work w = rig.f.last_work();
        if (trial == 0) first = w;
        CHECK(w.multiply_adds == first.multiply_adds);
        CHECK(w.kernel_calls == first.kernel_calls);
        CHECK(w.network_calls == first.network_calls);
      }
      CHECK(first.multiply_adds > 0u);
      CHECK(first.network_calls == (s == Strategy::kJoint ? 1u : s == Strategy::kIterative ? 6u : 3u));
    }
  }
}
