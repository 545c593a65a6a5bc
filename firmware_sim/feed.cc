#include "firmware_sim/feed.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace trajcast::firmware_sim {

namespace {

// SplitMix64: tiny, portable and the same on every platform (std distributions are not).
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }  // [0, 1)

 private:
  uint64_t state_;
};

void CheckProbability(double p, const char* name) {
  if (!(p >= 0.0 && p <= 1.0)) {
    throw std::invalid_argument(std::string("fault probability --") + name + " must be in [0, 1]");
  }
}

// Ids up to here are usable; UINT32_MAX is reserved for the simulator's warm-up vehicle.
constexpr uint64_t kMaxIds = std::numeric_limits<uint32_t>::max() - 1;

uint32_t AddVehicle(Feed& feed, uint32_t sequence, int64_t track_id, VehicleOrigin origin) {
  if (feed.vehicles.size() >= kMaxIds) throw std::runtime_error("the replay has too many vehicles");
  feed.vehicles.push_back(FeedVehicle{sequence, track_id, origin});
  return static_cast<uint32_t>(feed.vehicles.size() - 1);
}

}  // namespace

const char* VehicleOriginName(VehicleOrigin origin) {
  switch (origin) {
    case VehicleOrigin::kTrack: return "track";
    case VehicleOrigin::kIdSwitch: return "id_switch";
    case VehicleOrigin::kBurst: return "burst";
  }
  return "unknown";
}

namespace {

// What the steps of BuildFeed hand each other: per sequence its frame range and first replay frame,
// per replay frame the on-time and the late (shuffled) arrivals.
struct FeedLayout {
  std::vector<uint32_t> track_sequence;  // [track]
  std::vector<int64_t> seq_min, seq_max;
  std::vector<uint64_t> seq_first_replay;
  uint64_t total_frames = 0;
  std::vector<std::vector<FeedObservation>> on_time, late;  // [replay frame]
};

// Sequences in order of first appearance, their frame ranges, and one replay frame per source
// frame of each, sequence after sequence.
FeedLayout LayOutFrames(const formats::TracksFile& tracks, Feed& feed) {
  FeedLayout l;
  std::map<std::string, uint32_t> sequence_index;
  l.track_sequence.assign(tracks.tracks.size(), 0);
  for (size_t t = 0; t < tracks.tracks.size(); ++t) {
    const formats::Track& track = tracks.tracks[t];
    if (track.observations.empty()) continue;
    auto [it, inserted] = sequence_index.emplace(track.sequence, static_cast<uint32_t>(feed.sequences.size()));
    if (inserted) {
      feed.sequences.push_back(track.sequence);
      l.seq_min.push_back(track.observations.front().frame);
      l.seq_max.push_back(track.observations.back().frame);
    }
    const uint32_t s = it->second;
    l.track_sequence[t] = s;
    l.seq_min[s] = std::min(l.seq_min[s], track.observations.front().frame);
    l.seq_max[s] = std::max(l.seq_max[s], track.observations.back().frame);
    feed.clean_observations += track.observations.size();
  }
  if (feed.clean_observations == 0) throw std::runtime_error("the tracks hold no observation to replay");
  l.seq_first_replay.assign(feed.sequences.size(), 0);
  for (size_t s = 0; s < feed.sequences.size(); ++s) {
    l.seq_first_replay[s] = l.total_frames;
    l.total_frames += static_cast<uint64_t>(l.seq_max[s] - l.seq_min[s]) + 1;
    if (l.total_frames > kMaxIds) throw std::runtime_error("the replay has more than 2^32 - 2 frames");
  }
  feed.frames.resize(l.total_frames);
  for (size_t s = 0; s < feed.sequences.size(); ++s) {
    for (int64_t fr = l.seq_min[s]; fr <= l.seq_max[s]; ++fr) {
      FeedFrame& frame = feed.frames[l.seq_first_replay[s] + static_cast<uint64_t>(fr - l.seq_min[s])];
      frame.sequence = static_cast<uint32_t>(s);
      frame.source_frame = fr;
      frame.last_of_sequence = fr == l.seq_max[s];
    }
  }
  l.on_time.resize(l.total_frames);
  l.late.resize(l.total_frames);
  return l;
}

// Every track's observations as arrivals, with the faults drawn per observation (five draws each,
// always in this order, so a seed gives the same feed whatever the probabilities).
void AddTrackArrivals(const formats::TracksFile& tracks, const FaultOptions& faults, FeedLayout& l, Feed& feed) {
  Rng rng(faults.seed);
  for (size_t t = 0; t < tracks.tracks.size(); ++t) {
    const formats::Track& track = tracks.tracks[t];
    if (track.observations.empty()) continue;
    const uint32_t s = l.track_sequence[t];
    uint32_t current = AddVehicle(feed, s, track.track_id, VehicleOrigin::kTrack);
    for (size_t i = 0; i < track.observations.size(); ++i) {
      const formats::Observation& obs = track.observations[i];
      const double u_switch = rng.Uniform(), u_drop = rng.Uniform(), u_nan = rng.Uniform();
      const double u_shuffle = rng.Uniform(), u_duplicate = rng.Uniform();
      if (i > 0 && u_switch < faults.id_switch) {
        current = AddVehicle(feed, s, track.track_id, VehicleOrigin::kIdSwitch);
        ++feed.injected.id_switches;
      }
      if (u_drop < faults.drop) {
        ++feed.injected.dropped;
        continue;
      }
      const uint64_t replay = l.seq_first_replay[s] + static_cast<uint64_t>(obs.frame - l.seq_min[s]);
      FeedObservation o{current, static_cast<uint32_t>(replay), obs.cx, obs.cy, obs.w, obs.h};
      if (u_nan < faults.nan) {
        o.x = std::numeric_limits<float>::quiet_NaN();
        ++feed.injected.nan;
      }
      const bool delayed = u_shuffle < faults.shuffle && !feed.frames[replay].last_of_sequence;
      std::vector<FeedObservation>& arrivals = delayed ? l.late[replay + 1] : l.on_time[replay];
      if (delayed) ++feed.injected.shuffled;
      arrivals.push_back(o);
      if (u_duplicate < faults.duplicate) {
        arrivals.push_back(o);
        ++feed.injected.duplicated;
      }
    }
  }
}

// A burst of faults.burst new vehicles at one frame, inside the data's bounding box, with the data's
// mean box size, each moving straight for burst_length frames (within its sequence).
void AddBurst(const formats::TracksFile& tracks, const FaultOptions& faults, FeedLayout& l, Feed& feed) {
  const int64_t b = faults.burst_frame < 0 ? static_cast<int64_t>(l.total_frames / 2) : faults.burst_frame;
  if (b >= static_cast<int64_t>(l.total_frames)) {
    throw std::invalid_argument("--burst-frame " + std::to_string(b) + " is outside the replay (" +
                                std::to_string(l.total_frames) + " frames)");
  }
  float x_lo = std::numeric_limits<float>::max(), x_hi = std::numeric_limits<float>::lowest();
  float y_lo = x_lo, y_hi = x_hi;
  double w_sum = 0, h_sum = 0, n_obs = 0;
  for (const formats::Track& track : tracks.tracks) {
    for (const formats::Observation& obs : track.observations) {
      x_lo = std::min(x_lo, obs.cx), x_hi = std::max(x_hi, obs.cx);
      y_lo = std::min(y_lo, obs.cy), y_hi = std::max(y_hi, obs.cy);
      w_sum += obs.w, h_sum += obs.h, n_obs += 1;
    }
  }
  const float bw = n_obs > 0 ? static_cast<float>(w_sum / n_obs) : 0.0f;
  const float bh = n_obs > 0 ? static_cast<float>(h_sum / n_obs) : 0.0f;
  Rng burst_rng(faults.seed ^ 0xD1B54A32D192ED03ull);
  const uint32_t s = feed.frames[static_cast<size_t>(b)].sequence;
  for (uint32_t k = 0; k < faults.burst; ++k) {
    const uint32_t id = AddVehicle(feed, s, -static_cast<int64_t>(k) - 1, VehicleOrigin::kBurst);
    const double x0 = x_lo + (x_hi - x_lo) * burst_rng.Uniform();
    const double y0 = y_lo + (y_hi - y_lo) * burst_rng.Uniform();
    const double vx = 6.0 * burst_rng.Uniform() - 3.0, vy = 2.0 * burst_rng.Uniform() - 1.0;
    for (uint32_t j = 0; j < faults.burst_length; ++j) {
      const uint64_t r = static_cast<uint64_t>(b) + j;
      if (r >= l.total_frames || feed.frames[r].sequence != s) break;
      l.on_time[r].push_back(FeedObservation{id, static_cast<uint32_t>(r), static_cast<float>(x0 + vx * j),
                                             static_cast<float>(y0 + vy * j), bw, bh});
      ++feed.injected.burst_observations;
    }
    ++feed.injected.burst_vehicles;
  }
}

}  // namespace

Feed BuildFeed(const formats::TracksFile& tracks, const FaultOptions& faults) {
  CheckProbability(faults.drop, "drop");
  CheckProbability(faults.nan, "nan");
  CheckProbability(faults.duplicate, "duplicate");
  CheckProbability(faults.shuffle, "shuffle");
  CheckProbability(faults.id_switch, "id-switch");
  Feed feed;
  FeedLayout l = LayOutFrames(tracks, feed);
  AddTrackArrivals(tracks, faults, l, feed);
  if (faults.burst > 0) AddBurst(tracks, faults, l, feed);
  // Arrivals per replay frame: on-time observations first, then the late (shuffled) ones.
  for (uint64_t r = 0; r < l.total_frames; ++r) {
    FeedFrame& frame = feed.frames[r];
    frame.first_observation = static_cast<uint32_t>(feed.observations.size());
    feed.observations.insert(feed.observations.end(), l.on_time[r].begin(), l.on_time[r].end());
    feed.observations.insert(feed.observations.end(), l.late[r].begin(), l.late[r].end());
    if (feed.observations.size() > kMaxIds) throw std::runtime_error("the replay has too many observations");
    frame.observation_count = static_cast<uint32_t>(feed.observations.size()) - frame.first_observation;
  }
  return feed;
}

}  // namespace trajcast::firmware_sim
