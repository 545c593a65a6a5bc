// firmware_sim with a box-input model (schema 1.3): every observation goes through ObserveBox
// with the tracks' w, h; tracks without box sizes are refused.
#include <doctest/doctest.h>

#include <cmath>

#include "tests/firmware_sim/sim_fixtures.h"

namespace {

using namespace trajcast::firmware_sim;
using namespace trajcast::firmware_sim::testing;
using trajcast::Status;

std::vector<uint8_t> BoxModelBytes() {
  trajcast::testing::SmallModelOptions o;
  o.box_inputs = true;
  return trajcast::formats::BuildModelFile(trajcast::testing::SmallModel(o));
}

// Two tracks whose boxes grow; scale multiplies every w, h.
trajcast::formats::TracksFile GrowingTracks(float scale) {
  trajcast::formats::TracksFile f = Tracks({LinearTrack(1, 0, 29), LinearTrack(2, 3, 40, 300, 150, -2, 1)});
  for (auto& t : f.tracks) {
    for (size_t i = 0; i < t.observations.size(); ++i) {
      t.observations[i].w = scale * (40.0f + 2.0f * static_cast<float>(i));
      t.observations[i].h = scale * (30.0f + 1.0f * static_cast<float>(i));
    }
  }
  return f;
}

}  // namespace

TEST_SUITE("firmware_sim.box") {
  TEST_CASE("a box model replays: every observation is accepted, forecasts as for an (x, y) model, no heap") {
    const Feed feed = BuildFeed(GrowingTracks(1.0f), FaultOptions());
    const SimResult box = Run(BoxModelBytes(), feed, RuleOptions());
    const SimResult xy = Run(SmallModelBytes(), feed, RuleOptions());
    CHECK(box.model.input_channels == 4u);
    CHECK(xy.model.input_channels == 2u);
    CHECK(StatusCount(box.observe_status, Status::kOk) == box.observations);
    CHECK(StatusCount(box.observe_status, Status::kBoxRequired) == 0);
    CHECK(box.forecasts == xy.forecasts);
    CHECK(box.forecasts == (30 - (kAlpha - 1)) + (38 - (kAlpha - 1)));
    CHECK(box.mirror_mismatches == 0);
    CHECK(box.heap_allocations_after_init == 0);
    CHECK(box.arena_used_bytes == box.arena_required_bytes);
    CHECK(std::isfinite(box.all.ade));
  }

  TEST_CASE("the replay hands the tracks' box sizes to the runtime: other sizes, other forecasts") {
    const SimResult a = Run(BoxModelBytes(), BuildFeed(GrowingTracks(1.0f), FaultOptions()), RuleOptions());
    const SimResult b = Run(BoxModelBytes(), BuildFeed(GrowingTracks(2.0f), FaultOptions()), RuleOptions());
    REQUIRE(a.forecasts == b.forecasts);
    CHECK(std::abs(a.all.ade - b.all.ade) > 1e-6);
    // An (x, y) model never sees the box: its scores do not move.
    const SimResult c = Run(SmallModelBytes(), BuildFeed(GrowingTracks(1.0f), FaultOptions()), RuleOptions());
    const SimResult d = Run(SmallModelBytes(), BuildFeed(GrowingTracks(2.0f), FaultOptions()), RuleOptions());
    CHECK(c.all.ade == d.all.ade);
  }

  TEST_CASE("tracks without box sizes are refused for a box model") {
    trajcast::formats::TracksFile f = GrowingTracks(0.0f);  // w = h = 0 everywhere
    const Feed feed = BuildFeed(f, FaultOptions());
    CHECK_THROWS_WITH_AS(Run(BoxModelBytes(), feed, RuleOptions()),
                         doctest::Contains("the tracks carry none"), RuntimeError);
  }
}
