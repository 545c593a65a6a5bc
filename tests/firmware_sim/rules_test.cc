// The replay rules of firmware_sim/simulator.h, each with exact expected counts. Every test runs
// with degraded mode off and a deadline nobody misses, so no result depends on the machine.
#include <doctest/doctest.h>

#include <cmath>

#include "tests/firmware_sim/sim_fixtures.h"

namespace {

using namespace trajcast::firmware_sim;
using namespace trajcast::firmware_sim::testing;
using trajcast::Status;

// A feed written by hand: arrivals[r] is what arrives in replay frame r (one sequence).
Feed ManualFeed(const std::vector<std::vector<FeedObservation>>& arrivals, uint32_t vehicles) {
  Feed f;
  f.sequences = {"manual"};
  for (uint32_t v = 0; v < vehicles; ++v) f.vehicles.push_back(FeedVehicle{0, v, VehicleOrigin::kTrack});
  for (size_t r = 0; r < arrivals.size(); ++r) {
    FeedFrame fr;
    fr.sequence = 0;
    fr.source_frame = static_cast<int64_t>(r);
    fr.first_observation = static_cast<uint32_t>(f.observations.size());
    fr.observation_count = static_cast<uint32_t>(arrivals[r].size());
    fr.last_of_sequence = r + 1 == arrivals.size();
    f.frames.push_back(fr);
    f.observations.insert(f.observations.end(), arrivals[r].begin(), arrivals[r].end());
    f.clean_observations += arrivals[r].size();
  }
  return f;
}

const std::vector<uint8_t>& Model() {
  static const std::vector<uint8_t> m = SmallModelBytes();
  return m;
}

}  // namespace

TEST_SUITE("firmware_sim.rules") {
  TEST_CASE("a track gets a forecast every frame once it has alpha observations, and only arrived steps are scored") {
    const Feed feed = BuildFeed(Tracks({LinearTrack(1, 0, 29)}), FaultOptions());
    const SimResult r = Run(Model(), feed, RuleOptions());
    CHECK(r.frames == 30);
    CHECK(r.observations == 30);
    CHECK(StatusCount(r.observe_status, Status::kOk) == 30);
    CHECK(r.forecasts == 30 - (kAlpha - 1));  // frames 7..29
    CHECK(r.network_forecasts == r.forecasts);
    CHECK(r.degraded_forecasts == 0);
    CHECK(r.vehicles_max == 1);
    CHECK(r.history_restarts == 0);
    CHECK(r.end_of_sequence_removals == 1);
    CHECK(r.mirror_mismatches == 0);
    // The forecast of the last frame has no future in the replay; the last with a full future
    // was made at frame 29 - horizon.
    CHECK(r.unscored_forecasts == 1);
    CHECK(r.all.ade_count == 22);
    CHECK(r.all.fde_count == 29 - kHorizon - (kAlpha - 1) + 1);
    CHECK(std::isfinite(r.all.ade));
    CHECK(r.cv_baseline.ade < 1e-3);  // a straight line is what constant velocity predicts
    CHECK(r.vehicles.at(0).forecasts == r.forecasts);
    CHECK(r.vehicles.at(0).error.ade_count == 22);
    CHECK(r.work_constant);
    CHECK(r.work_per_forecast.multiply_adds > 0);
  }

  TEST_CASE("with every K only frames divisible by K forecast") {
    const Feed feed = BuildFeed(Tracks({LinearTrack(1, 0, 29)}), FaultOptions());
    SimOptions o = RuleOptions();
    o.every = 3;
    const SimResult r = Run(Model(), feed, o);
    CHECK(r.forecasts == 7);  // frames 9, 12, ..., 27
  }

  TEST_CASE("while the runtime is full, new vehicles are refused and counted on every observation") {
    const Feed feed = BuildFeed(Tracks({LinearTrack(1, 0, 19), LinearTrack(2, 0, 19, 300), LinearTrack(3, 0, 19, 500),
                                        LinearTrack(4, 0, 19, 700)}),
                                FaultOptions());
    const SimResult r = Run(Model(), feed, RuleOptions(2));
    CHECK(r.refused_observations == 40);
    CHECK(r.refused_vehicles == 2);
    CHECK(StatusCount(r.observe_status, Status::kCapacityFull) == 40);
    CHECK(r.vehicles_max == 2);
    CHECK(r.forecasts == 2 * (20 - (kAlpha - 1)));
    CHECK(r.vehicles.at(2).refused == 20);
    CHECK(r.vehicles.at(2).forecasts == 0);
  }

  TEST_CASE("a vehicle missing for evict_after frames is removed and its slot goes to a waiting vehicle") {
    const Feed feed = BuildFeed(Tracks({LinearTrack(1, 0, 9), LinearTrack(2, 0, 30, 400)}), FaultOptions());
    SimOptions o = RuleOptions(1);
    o.evict_after = 3;
    const SimResult r = Run(Model(), feed, o);
    CHECK(r.evictions == 1);  // vehicle 1, after frame 12 (last seen at 9)
    CHECK(r.vehicles.at(1).refused == 13);  // frames 0..12, admitted at 13
    CHECK(r.vehicles.at(0).forecasts == 3);   // frames 7, 8, 9 (not while unseen)
    CHECK(r.vehicles.at(1).forecasts == 11);  // ready at 13 + 7 = 20, then 20..30
    CHECK(r.end_of_sequence_removals == 1);
    CHECK(StatusCount(r.remove_status, Status::kOk) == 2);
  }

  TEST_CASE("with evict_after 0 nobody is evicted") {
    const Feed feed = BuildFeed(Tracks({LinearTrack(1, 0, 9), LinearTrack(2, 0, 30, 400)}), FaultOptions());
    SimOptions o = RuleOptions(1);
    o.evict_after = 0;
    const SimResult r = Run(Model(), feed, o);
    CHECK(r.evictions == 0);
    CHECK(r.vehicles.at(1).refused == 31);
  }

  TEST_CASE("a gap in a track restarts its history: no forecast until alpha new observations") {
    const Feed feed = BuildFeed(Tracks({LinearTrack(1, 0, 29, 100, 200, 3, -1, {10, 11})}), FaultOptions());
    const SimResult r = Run(Model(), feed, RuleOptions());
    CHECK(r.history_restarts == 1);
    CHECK(r.forecasts == 3 + 11);  // 7..9, then 19..29
    CHECK(r.all.ade_count == 13);   // all but the last frame's
    CHECK(r.all.fde_count == 8);    // last steps at 13, 14, 15 and 25..29
    CHECK(r.mirror_mismatches == 0);
  }

  TEST_CASE("an out-of-order or repeated frame is counted, dropped, and changes nothing else") {
    std::vector<std::vector<FeedObservation>> arrivals(12);
    for (uint32_t f = 0; f < 12; ++f) arrivals[f].push_back({0, f, 100.0f + 3.0f * f, 50.0f});
    arrivals[10].push_back({0, 9, 1.0f, 1.0f});     // older than the last frame
    arrivals[10].push_back({0, 10, 2.0f, 2.0f});    // the same frame again
    const SimResult r = Run(Model(), ManualFeed(arrivals, 1), RuleOptions());
    CHECK(StatusCount(r.observe_status, Status::kOutOfOrderFrame) == 2);
    CHECK(StatusCount(r.observe_status, Status::kOk) == 12);
    CHECK(r.history_restarts == 0);
    CHECK(r.forecasts == 5);  // frames 7..11: the history was not disturbed
  }

  TEST_CASE("sequences are replayed one after another and nobody carries over") {
    const Feed feed = BuildFeed(Tracks({LinearTrack(1, 0, 9, 100, 200, 3, -1, {}, "a"),
                                        LinearTrack(1, 100, 119, 100, 200, 3, -1, {}, "b")}),
                                FaultOptions());
    REQUIRE(feed.vehicles.size() == 2);
    const SimResult r = Run(Model(), feed, RuleOptions());
    CHECK(r.frames == 30);
    CHECK(r.end_of_sequence_removals == 2);
    CHECK(r.history_restarts == 0);
    CHECK(r.forecasts == 3 + 13);
  }
}

TEST_SUITE("firmware_sim.degraded") {
  TEST_CASE("when the budget cannot fit a forecast, vehicles get a constant-velocity forecast flagged degraded") {
    const Feed feed = BuildFeed(Tracks({LinearTrack(1, 0, 29)}), FaultOptions());
    SimOptions o = RuleOptions();
    o.degraded_mode = true;
    o.deadline_us = 1e-3;  // one nanosecond: no forecast fits
    const SimResult r = Run(Model(), feed, o);
    CHECK(r.forecasts == 23);
    CHECK(r.degraded_forecasts == 23);
    CHECK(r.network_forecasts == 0);
    CHECK(r.degraded.ade_count == 22);
    CHECK(r.degraded.ade < 1e-3);  // constant velocity is exact on a straight line
    CHECK(r.deadline_misses >= 1);
    CHECK(r.vehicles.at(0).degraded == 23);
  }

  TEST_CASE("without degraded mode the network always runs, however late") {
    const Feed feed = BuildFeed(Tracks({LinearTrack(1, 0, 29)}), FaultOptions());
    SimOptions o = RuleOptions();
    o.degraded_mode = false;
    o.deadline_us = 1e-3;
    const SimResult r = Run(Model(), feed, o);
    CHECK(r.degraded_forecasts == 0);
    CHECK(r.network_forecasts == 23);
    CHECK(r.deadline_misses >= 23);  // every frame with a network forecast is late
  }
}
