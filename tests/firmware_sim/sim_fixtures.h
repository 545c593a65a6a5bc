// Tracks, feeds and models for the firmware simulator's tests.
#ifndef TRAJCAST_TESTS_FIRMWARE_SIM_SIM_FIXTURES_H_
#define TRAJCAST_TESTS_FIRMWARE_SIM_SIM_FIXTURES_H_

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "firmware_sim/feed.h"
#include "firmware_sim/simulator.h"
#include "formats/model_file.h"
#include "formats/tracks_csv.h"
#include "tests/support/model_fixtures.h"

namespace trajcast::firmware_sim::testing {

// A track moving at constant velocity over frames [first, last], optionally without some frames.
inline formats::Track LinearTrack(int64_t id, int64_t first, int64_t last, float x0 = 100, float y0 = 200,
                                  float vx = 3, float vy = -1, const std::vector<int64_t>& missing = {},
                                  const std::string& sequence = "seq") {
  formats::Track t;
  t.sequence = sequence;
  t.track_id = id;
  for (int64_t f = first; f <= last; ++f) {
    bool skip = false;
    for (int64_t m : missing) skip = skip || m == f;
    if (skip) continue;
    formats::Observation o;
    o.frame = f;
    o.cx = x0 + vx * static_cast<float>(f - first);
    o.cy = y0 + vy * static_cast<float>(f - first);
    o.w = 40, o.h = 30;
    t.observations.push_back(o);
  }
  return t;
}

inline formats::TracksFile Tracks(std::vector<formats::Track> tracks) {
  formats::TracksFile f;
  f.tracks = std::move(tracks);
  return f;
}

// The small test model: alpha 8, beta 14 (horizon 6), random weights.
inline std::vector<uint8_t> SmallModelBytes(uint32_t seed = 1) {
  trajcast::testing::SmallModelOptions o;
  o.seed = seed;
  return formats::BuildModelFile(trajcast::testing::SmallModel(o));
}
inline constexpr uint32_t kAlpha = 8;
inline constexpr uint32_t kHorizon = 6;

// Options that make every rule test independent of the machine's speed: no degraded mode, a
// deadline nobody misses.
inline SimOptions RuleOptions(uint32_t max_vehicles = 8) {
  SimOptions o;
  o.max_vehicles = max_vehicles;
  o.deadline_us = 1e9;
  o.degraded_mode = false;
  o.warmup_forecasts = 2;
  return o;
}

inline SimResult Run(const std::vector<uint8_t>& model, const Feed& feed, const SimOptions& options) {
  return Simulate(model.data(), model.size(), feed, options);
}

inline uint64_t StatusCount(const StatusCounts& c, Status s) { return c[static_cast<size_t>(s)]; }

// A fresh, empty directory under the build tree for one test.
inline std::string TempDir(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(TRAJCAST_BINARY_DIR) / "tests_tmp" / "firmware_sim" / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

}  // namespace trajcast::firmware_sim::testing

#endif  // TRAJCAST_TESTS_FIRMWARE_SIM_SIM_FIXTURES_H_
