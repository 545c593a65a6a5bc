// firmware_sim with schema 1.6 models: an ensemble (the mean of its members, K times the work)
// and a Flatten model replay like any other, without heap after Init.
#include <doctest/doctest.h>

#include <cmath>

#include "tests/firmware_sim/sim_fixtures.h"

namespace {

using namespace trajcast::firmware_sim;
using namespace trajcast::firmware_sim::testing;

trajcast::formats::ModelSpec Member(uint32_t seed) {
  trajcast::testing::SmallModelOptions o;
  o.seed = seed;
  return trajcast::testing::SmallModel(o);
}

// Members of the given seeds, one after another (schema 1.6).
std::vector<uint8_t> EnsembleBytes(const std::vector<uint32_t>& seeds) {
  trajcast::formats::ModelSpec e = Member(seeds[0]);
  for (size_t k = 1; k < seeds.size(); ++k) {
    const auto m = Member(seeds[k]);
    e.networks.insert(e.networks.end(), m.networks.begin(), m.networks.end());
  }
  e.ensemble_size = static_cast<uint32_t>(seeds.size());
  return trajcast::formats::BuildModelFile(e);
}

Feed TwoTracks() {
  return BuildFeed(Tracks({LinearTrack(1, 0, 29), LinearTrack(2, 3, 40, 300, 150, -2, 1)}), FaultOptions());
}

}  // namespace

TEST_SUITE("firmware_sim.ensemble") {
  TEST_CASE("an ensemble of one member three times forecasts as the member, with three times its work") {
    const Feed feed = TwoTracks();
    const SimResult one = Run(SmallModelBytes(1), feed, RuleOptions());
    const SimResult three = Run(EnsembleBytes({1, 1, 1}), feed, RuleOptions());
    CHECK(three.model.ensemble_size == 3u);
    CHECK(three.forecasts == one.forecasts);
    CHECK(three.all.ade == doctest::Approx(one.all.ade).epsilon(1e-6));  // (3 y) / 3, within float rounding
    CHECK(three.work_per_forecast.multiply_adds == 3 * one.work_per_forecast.multiply_adds);
    CHECK(three.work_constant);
    CHECK(three.heap_allocations_after_init == 0);
    CHECK(three.mirror_mismatches == 0);
    CHECK(three.arena_used_bytes == three.arena_required_bytes);
  }

  TEST_CASE("an ensemble of two members is neither member, and a Flatten MLP replays") {
    const Feed feed = TwoTracks();
    const SimResult a = Run(SmallModelBytes(1), feed, RuleOptions());
    const SimResult b = Run(SmallModelBytes(2), feed, RuleOptions());
    const SimResult ab = Run(EnsembleBytes({1, 2}), feed, RuleOptions());
    CHECK(ab.model.ensemble_size == 2u);
    CHECK(std::abs(ab.all.ade - a.all.ade) > 1e-6);
    CHECK(std::abs(ab.all.ade - b.all.ade) > 1e-6);
    trajcast::testing::SmallModelOptions o;
    o.filters = {};
    o.pool = trajcast::formats::LayerKind::kFlatten;
    const SimResult mlp = Run(trajcast::formats::BuildModelFile(trajcast::testing::SmallModel(o)), feed, RuleOptions());
    CHECK(mlp.forecasts == a.forecasts);
    CHECK(mlp.model.batch_capacity == 16u);
    CHECK(mlp.heap_allocations_after_init == 0);
    CHECK(std::isfinite(mlp.all.ade));
  }
}
