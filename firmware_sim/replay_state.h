// The replay's small pieces of state and the statistics it reports (internal to firmware_sim;
// simulator.cc is the only user).
#ifndef TRAJCAST_FIRMWARE_SIM_REPLAY_STATE_H_
#define TRAJCAST_FIRMWARE_SIM_REPLAY_STATE_H_

#include <algorithm>
#include <bitset>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "firmware_sim/simulator.h"
#include "trajcast/extrapolate.h"

namespace trajcast::firmware_sim::replay {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

inline size_t StatusIndex(Status s) {
  const auto v = static_cast<size_t>(static_cast<int32_t>(s));
  return v < kStatusSlots ? v : kStatusSlots - 1;
}

// One forecast waiting for its future.
struct Pending {
  uint32_t origin = 0;
  bool degraded = false;
  uint32_t scored = 0;
  double error_sum = 0, cv_error_sum = 0;
  double final_error = kNaN, cv_final_error = kNaN;
  std::bitset<kMaxHorizon> done;
};

// The simulator's own state of one tracked vehicle (what an ECU integration keeps anyway for a
// fallback forecast), plus its FIFO of pending forecasts.
struct Slot {
  bool active = false;
  bool leaving = false;  // evicted in this frame's timed part, finalised in the untimed part
  uint32_t vehicle = 0;
  uint32_t last_frame = 0;    // stamp of the last accepted observation
  uint32_t accepted_in = 0;   // replay frame in which it arrived
  uint32_t run = 0;  // consecutive accepted observations, as the runtime counts them
  float last_x = 0, last_y = 0, prev_x = 0, prev_y = 0;
  uint32_t head = 0, count = 0;  // pending ring
};

struct Accumulator {
  double ade_sum = 0, fde_sum = 0;
  uint64_t ade_n = 0, fde_n = 0;
  void Add(double ade, double fde) {
    ade_sum += ade, ++ade_n;
    if (!std::isnan(fde)) fde_sum += fde, ++fde_n;
  }
  ErrorMeans Means() const {
    ErrorMeans m;
    m.ade_count = ade_n, m.fde_count = fde_n;
    m.ade = ade_n ? ade_sum / static_cast<double>(ade_n) : kNaN;
    m.fde = fde_n ? fde_sum / static_cast<double>(fde_n) : kNaN;
    return m;
  }
};

struct FrameForecast {
  uint32_t slot = 0;
  bool degraded = false;
};

inline void ConstantVelocity(const Slot& s, uint32_t horizon, float* out) {
  ExtrapolateConstantVelocity(s.last_x, s.last_y, s.prev_x, s.prev_y, 1, horizon, out);
}

inline double NearestRank(const std::vector<double>& sorted, double p) {
  const double n = static_cast<double>(sorted.size());
  size_t idx = static_cast<size_t>(std::ceil(p * n));
  idx = idx == 0 ? 0 : idx - 1;
  return sorted[std::min(idx, sorted.size() - 1)];
}

inline LatencyStats Stats(std::vector<double> v) {  // all zero when v is empty
  LatencyStats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.median = NearestRank(v, 0.5), s.p99 = NearestRank(v, 0.99), s.p999 = NearestRank(v, 0.999);
  s.max = v.back(), s.min = v.front();
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  return s;
}

// Aligned, exactly sized arena (the ECU's static arena: one block, allocated before Init).
struct Arena {
  explicit Arena(size_t bytes) : storage(bytes + 64) {
    const auto addr = reinterpret_cast<uintptr_t>(storage.data());
    data = storage.data() + ((64 - addr % 64) % 64);
  }
  std::vector<uint8_t> storage;
  uint8_t* data = nullptr;
};

}  // namespace trajcast::firmware_sim::replay

#endif  // TRAJCAST_FIRMWARE_SIM_REPLAY_STATE_H_
