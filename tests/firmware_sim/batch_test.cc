// Batch mode (one ForecastAll per frame) against single mode (one Forecast per vehicle): the same
// forecasts for every vehicle, fewer network calls, and a report that says which mode ran and
// what its latency figures mean (per frame, per forecast).
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "firmware_sim/report.h"
#include "tests/firmware_sim/sim_fixtures.h"
#include "toolchain/export/fold.h"

namespace {

using namespace trajcast::firmware_sim;
using namespace trajcast::firmware_sim::testing;

// The small model with linear activations, in the exporter's folded form (batch capacity 16).
const std::vector<uint8_t>& FoldedModel() {
  static const std::vector<uint8_t> m = [] {
    trajcast::testing::SmallModelOptions o;
    o.activation = trajcast::formats::Activation::kLinear;
    return trajcast::formats::BuildModelFile(trajcast::exporter::FoldModel(trajcast::testing::SmallModel(o)));
  }();
  return m;
}

// 22 vehicles at once (a group of 16 and one of 6), some leaving early (still ready in the runtime
// until evicted, so ForecastAll runs them too), one with a gap, at different speeds.
Feed BusyFeed() {
  std::vector<trajcast::formats::Track> tracks;
  for (int64_t id = 0; id < 22; ++id) {
    const int64_t last = id % 5 == 0 ? 25 : 59;
    const std::vector<int64_t> missing = id == 3 ? std::vector<int64_t>{30} : std::vector<int64_t>{};
    const float k = static_cast<float>(id);
    tracks.push_back(LinearTrack(id, id % 4, last, 50 + 30 * k, 400 - 7 * k, 1 + 0.25f * k, -0.5f + 0.1f * k, missing));
  }
  return BuildFeed(Tracks(tracks), FaultOptions());
}

SimResult RunMode(const std::vector<uint8_t>& model, const Feed& feed, bool batch) {
  SimOptions o = RuleOptions(24);
  o.batch = batch;
  return Run(model, feed, o);
}

}  // namespace

TEST_SUITE("firmware_sim.batch") {
  TEST_CASE("batch and single modes give every vehicle the same forecasts") {
    const Feed feed = BusyFeed();
    const SimResult batch = RunMode(FoldedModel(), feed, true);
    const SimResult single = RunMode(FoldedModel(), feed, false);
    CHECK(batch.model.folded);
    CHECK(batch.model.batch_capacity == 16u);
    REQUIRE(batch.network_forecasts > 100u);
    CHECK(batch.network_forecasts == single.network_forecasts);
    CHECK(batch.degraded_forecasts == 0u);
    CHECK(batch.mirror_mismatches == 0u);
    CHECK(single.mirror_mismatches == 0u);
    CHECK(batch.work_constant);
    CHECK(single.work_constant);
    CHECK(batch.heap_allocations_after_init == 0u);
    REQUIRE(batch.vehicles.size() == single.vehicles.size());
    size_t scored = 0;
    for (size_t v = 0; v < batch.vehicles.size(); ++v) {
      CAPTURE(v);
      CHECK(batch.vehicles[v].forecasts == single.vehicles[v].forecasts);
      const ErrorMeans& b = batch.vehicles[v].error;
      const ErrorMeans& s = single.vehicles[v].error;
      CHECK(b.ade_count == s.ade_count);
      if (b.ade_count == 0) continue;
      ++scored;
      CHECK(b.ade == s.ade);  // ForecastSelected computes each vehicle exactly as Forecast does
      CHECK(b.fde_count == s.fde_count);
      if (b.fde_count > 0) CHECK(b.fde == s.fde);
    }
    CHECK(scored == batch.vehicles.size());
    CHECK(batch.all.ade == single.all.ade);
    // Fewer network calls: one per forecasting frame instead of one per vehicle.
    CHECK(single.network_calls == single.network_forecasts);
    CHECK(batch.network_calls < single.network_calls / 5);
    // Vehicles that left are still ready until evicted; batch mode names the vehicles due in the
    // frame (ForecastSelected), so it runs exactly the forecasts single mode runs, and no more.
    CHECK(batch.batch_unrequested_forecasts == 0u);
    CHECK(single.batch_unrequested_forecasts == 0u);
  }

  TEST_CASE("a layer-form model (batch capacity 1) runs in batch mode with the same forecasts") {
    const Feed feed = BusyFeed();
    const std::vector<uint8_t> model = SmallModelBytes();
    const SimResult batch = RunMode(model, feed, true);
    const SimResult single = RunMode(model, feed, false);
    CHECK(batch.model.batch_capacity == 1u);
    CHECK(batch.network_forecasts == single.network_forecasts);
    CHECK(batch.all.ade == single.all.ade);
    CHECK(batch.all.fde == single.all.fde);
    CHECK(batch.batch_cost_estimate_us.size() == 1u);
  }

  TEST_CASE("the report says which mode ran, per-frame and per-forecast latency, and the batch estimates") {
    const Feed feed = BusyFeed();
    const SimResult batch = RunMode(FoldedModel(), feed, true);
    const SimResult single = RunMode(FoldedModel(), feed, false);
    ReportInputs in;
    const nlohmann::ordered_json jb = ReportJson(batch, feed, in);
    const nlohmann::ordered_json js = ReportJson(single, feed, in);
    CHECK(jb["settings"]["forecast_mode"] == "batch");
    CHECK(js["settings"]["forecast_mode"] == "single");
    CHECK(jb["batch_capacity"] == 16);
    for (const auto* j : {&jb, &js}) {
      for (const char* key : {"median", "p99", "p999", "max", "mean", "min"}) {
        CAPTURE(key);
        REQUIRE((*j)["forecast_latency_us"].contains(key));
        REQUIRE((*j)["latency_us"].contains(key));
      }
      // A forecast's share of a frame is at most the frame: per forecast <= per frame, in the median too.
      CHECK((*j)["forecast_latency_us"]["min"].get<double>() > 0);
      CHECK((*j)["forecast_latency_us"]["max"].get<double>() <= (*j)["latency_us"]["max"].get<double>());
      CHECK((*j)["counts"].contains("network_calls"));
      CHECK((*j)["counts"].contains("batch_unrequested_forecasts"));
      CHECK((*j)["timing"].contains("batch_fallback_frames"));
    }
    CHECK(jb["counts"]["network_calls"] == batch.network_calls);
    CHECK(jb["counts"]["batch_unrequested_forecasts"] == batch.batch_unrequested_forecasts);
    // One estimate per group size 1..16, never cheaper for more vehicles; none in single mode.
    const auto& est = jb["timing"]["batch_cost_estimate_us"];
    REQUIRE(est.size() == 16u);
    for (size_t g = 1; g < est.size(); ++g) CHECK(est[g].get<double>() >= est[g - 1].get<double>());
    CHECK(est[0].get<double>() > 0);
    CHECK(js["timing"]["batch_cost_estimate_us"].empty());
  }

  TEST_CASE("degraded mode in batch mode: a budget no batch fits falls back to single forecasts, degraded per vehicle") {
    const Feed feed = BusyFeed();
    SimOptions o = RuleOptions(24);
    o.degraded_mode = true;
    o.deadline_us = 1e-3;  // 1 ns: nothing fits
    const SimResult r = Run(FoldedModel(), feed, o);
    CHECK(r.network_forecasts == 0u);
    CHECK(r.degraded_forecasts > 100u);
    CHECK(r.batch_fallback_frames > 0u);
    CHECK(r.network_calls == 0u);
    uint64_t per_vehicle = 0;
    for (const VehicleResult& v : r.vehicles) per_vehicle += v.degraded;
    CHECK(per_vehicle == r.degraded_forecasts);
  }
}
