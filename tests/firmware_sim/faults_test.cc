// Fault injection: each kind is injected, answered by a runtime status or rule, counted, and the
// replay goes on.
#include <doctest/doctest.h>

#include <cmath>
#include <numeric>

#include "tests/firmware_sim/sim_fixtures.h"

namespace {

using namespace trajcast::firmware_sim;
using namespace trajcast::firmware_sim::testing;
using trajcast::Status;

const std::vector<uint8_t>& Model() {
  static const std::vector<uint8_t> m = SmallModelBytes();
  return m;
}

uint64_t Sum(const StatusCounts& c) { return std::accumulate(c.begin(), c.end(), uint64_t{0}); }

trajcast::formats::TracksFile SixTracks() {
  return Tracks({LinearTrack(1, 0, 79), LinearTrack(2, 5, 60, 300, 100, -2, 1), LinearTrack(3, 20, 99, 600, 150, 1, 0),
                 LinearTrack(4, 0, 99, 50, 300, 4, -2, {30, 31, 32}), LinearTrack(5, 40, 99, 900, 250, -5, 0.5f),
                 LinearTrack(6, 10, 50, 700, 120, 0, 0)});
}

}  // namespace

TEST_SUITE("firmware_sim.faults") {
  TEST_CASE("dropped observations never arrive and are counted") {
    FaultOptions f;
    f.drop = 1;
    const Feed all_dropped = BuildFeed(Tracks({LinearTrack(1, 0, 29)}), f);
    CHECK(all_dropped.injected.dropped == 30);
    const SimResult r = Run(Model(), all_dropped, RuleOptions());
    CHECK(r.frames == 30);
    CHECK(r.observations == 0);
    CHECK(r.forecasts == 0);

    f.drop = 0.2;
    f.seed = 5;
    const Feed some = BuildFeed(SixTracks(), f);
    CHECK(some.injected.dropped > 0);
    CHECK(some.observations.size() == some.clean_observations - some.injected.dropped);
    const SimResult r2 = Run(Model(), some, RuleOptions());
    CHECK(r2.observations == some.observations.size());
    CHECK(r2.history_restarts > 0);  // a drop is a gap
  }

  TEST_CASE("NaN observations are answered kNonFiniteInput and not stored") {
    FaultOptions f;
    f.nan = 1;
    const SimResult r = Run(Model(), BuildFeed(Tracks({LinearTrack(1, 0, 29)}), f), RuleOptions());
    CHECK(StatusCount(r.observe_status, Status::kNonFiniteInput) == 30);
    CHECK(r.forecasts == 0);
    CHECK(r.vehicles_max == 0);

    f.nan = 0.25;
    f.seed = 3;
    const Feed feed = BuildFeed(SixTracks(), f);
    const SimResult r2 = Run(Model(), feed, RuleOptions());
    CHECK(feed.injected.nan > 0);
    CHECK(StatusCount(r2.observe_status, Status::kNonFiniteInput) == feed.injected.nan);
    CHECK(Sum(r2.observe_status) == r2.observations);
  }

  TEST_CASE("a duplicated observation is answered kOutOfOrderFrame and does not change the scores") {
    const Feed clean = BuildFeed(Tracks({LinearTrack(1, 0, 29)}), FaultOptions());
    FaultOptions f;
    f.duplicate = 1;
    const Feed dup = BuildFeed(Tracks({LinearTrack(1, 0, 29)}), f);
    CHECK(dup.injected.duplicated == 30);
    const SimResult a = Run(Model(), clean, RuleOptions());
    const SimResult b = Run(Model(), dup, RuleOptions());
    CHECK(StatusCount(b.observe_status, Status::kOutOfOrderFrame) == 30);
    CHECK(b.forecasts == a.forecasts);
    CHECK(b.all.ade_count == a.all.ade_count);
    CHECK(b.all.ade == doctest::Approx(a.all.ade));
    CHECK(b.all.fde == doctest::Approx(a.all.fde));
  }

  TEST_CASE("a shuffled observation arrives a frame late, late truth is still scored") {
    FaultOptions f;
    f.shuffle = 1;
    const Feed feed = BuildFeed(Tracks({LinearTrack(1, 0, 29)}), f);
    CHECK(feed.injected.shuffled == 29);  // not the sequence's last frame
    const SimResult r = Run(Model(), feed, RuleOptions());
    // Frames 1..28 each bring the previous frame's observation; frame 29 brings its own, then 28's.
    CHECK(StatusCount(r.observe_status, Status::kOutOfOrderFrame) == 1);
    CHECK(r.history_restarts == 1);
    CHECK(r.forecasts == 21);  // stamps 7..27, each in the frame after
    CHECK(r.all.ade_count == 21);
    CHECK(r.all.fde_count == 17);
    CHECK(r.cv_baseline.ade < 1e-3);
  }

  TEST_CASE("an identity switch makes a new vehicle, the old id is evicted") {
    FaultOptions f;
    f.id_switch = 1;
    const Feed feed = BuildFeed(Tracks({LinearTrack(1, 0, 29)}), f);
    CHECK(feed.injected.id_switches == 29);
    CHECK(feed.vehicles.size() == 30);
    SimOptions o = RuleOptions(2);
    o.evict_after = 1;
    const SimResult r = Run(Model(), feed, o);
    CHECK(r.forecasts == 0);
    CHECK(r.evictions == 29);
    CHECK(r.end_of_sequence_removals == 1);
    CHECK(r.vehicles_max == 2);
    CHECK(r.refused_observations == 0);
  }

  TEST_CASE("a burst of vehicles beyond capacity is refused and counted") {
    FaultOptions f;
    f.burst = 5;
    f.burst_length = 10;
    const Feed feed = BuildFeed(Tracks({LinearTrack(1, 0, 59)}), f);
    CHECK(feed.injected.burst_vehicles == 5);
    CHECK(feed.injected.burst_observations == 50);
    SimOptions o = RuleOptions(3);
    o.evict_after = 2;
    const SimResult r = Run(Model(), feed, o);
    CHECK(r.refused_vehicles == 3);
    CHECK(r.refused_observations == 30);
    CHECK(StatusCount(r.observe_status, Status::kCapacityFull) == 30);
    CHECK(r.vehicles_max == 3);
    CHECK(r.evictions == 2);
    CHECK(r.forecasts == 53 + 2 * 3);  // the track 7..59, two burst vehicles 37..39
  }

  TEST_CASE("a burst outside the replay and probabilities outside [0, 1] are rejected") {
    FaultOptions f;
    f.burst = 1;
    f.burst_frame = 30;
    CHECK_THROWS_AS(BuildFeed(Tracks({LinearTrack(1, 0, 29)}), f), std::invalid_argument);
    FaultOptions p;
    p.drop = 1.5;
    CHECK_THROWS_AS(BuildFeed(Tracks({LinearTrack(1, 0, 29)}), p), std::invalid_argument);
    p.drop = std::nan("");
    CHECK_THROWS_AS(BuildFeed(Tracks({LinearTrack(1, 0, 29)}), p), std::invalid_argument);
  }

  TEST_CASE("every fault at once: the replay completes, counts add up, and a seed reproduces it") {
    FaultOptions f;
    f.drop = f.nan = f.duplicate = f.shuffle = f.id_switch = 0.1;
    f.burst = 6;
    f.seed = 42;
    const Feed feed = BuildFeed(SixTracks(), f);
    SimOptions o = RuleOptions(4);
    const SimResult a = Run(Model(), feed, o);
    const SimResult b = Run(Model(), BuildFeed(SixTracks(), f), o);
    CHECK(a.heap_allocations_after_init == 0);
    CHECK(Sum(a.observe_status) == a.observations);
    CHECK(a.observations == feed.observations.size());
    CHECK(StatusCount(a.observe_status, Status::kNonFiniteInput) >= feed.injected.nan);
    CHECK(StatusCount(a.observe_status, Status::kOutOfOrderFrame) >= 1);
    CHECK(StatusCount(a.observe_status, Status::kCapacityFull) >= 1);
    CHECK(a.injected.id_switches > 0);
    CHECK(a.mirror_mismatches == 0);
    CHECK(Sum(a.forecast_status) == 0);
    // Same seed, same replay.
    CHECK(b.injected.dropped == a.injected.dropped);
    CHECK(b.injected.nan == a.injected.nan);
    CHECK(b.observe_status == a.observe_status);
    CHECK(b.forecasts == a.forecasts);
    CHECK(b.all.ade_count == a.all.ade_count);
    // Another seed, another fault pattern.
    f.seed = 43;
    const Feed other = BuildFeed(SixTracks(), f);
    CHECK((other.injected.dropped != feed.injected.dropped || other.injected.nan != feed.injected.nan ||
           other.injected.duplicated != feed.injected.duplicated || other.injected.shuffled != feed.injected.shuffled));
  }
}
