// The firmware simulator: replays a Feed through trajcast::Forecaster frame by frame, the way an
// ECU would run it, and measures what an ECU integrator needs (latency per frame, deadline misses,
// allocations, online accuracy). The runtime has no clock; the simulator holds it
// (std::chrono::steady_clock).
//
// Per replay frame f (the frame's compute time covers steps 1-3 only):
//  1. Observe every observation that arrives at f, in arrival order. kOk updates the simulator's
//     own small per-vehicle state (last two positions, last accepted frame). kCapacityFull: the
//     vehicle is refused for this observation and counted (refused_observations, and once per
//     vehicle in refused_vehicles); it is admitted when a slot is free again. kOutOfOrderFrame,
//     kNonFiniteInput: counted by status, dropped. A gap (the runtime restarts the vehicle's
//     history) is counted as a history restart.
//  2. Eviction: a tracked vehicle whose last accepted observation is evict_after or more frames
//     old is removed (Forecaster::Remove) and counted; its slot is free from now on.
//  3. Every `every` frames (f % every == 0): each ready vehicle (IsReady: alpha consecutive
//     observations) with an observation accepted in this frame gets a forecast (an unseen
//     vehicle keeps its previous one).
//     Batch mode (the default): one Forecaster::ForecastSelected for the frame, naming those
//     vehicles, which runs them in groups of the model's batch_capacity, so the weights are read
//     once per group, not once per vehicle; ready vehicles not seen in this frame cost nothing.
//     Degraded mode: before the call the simulator checks that the time spent in this frame plus
//     the estimated cost of a ForecastSelected of that many vehicles (per group size, the
//     median of `warmup_forecasts` timed warm-up calls after an untimed one; full groups plus
//     the last partial one) fits the deadline; if it does not, the
//     frame falls back to single mode (below) and counts a batch_fallback_frame.
//     Single mode (and the fallback): one Forecast per vehicle, visiting vehicles from a start
//     that rotates by one each frame; before each network forecast the simulator checks that the
//     time spent in this frame plus the cost of one forecast (the median of `warmup_forecasts`
//     timed warm-up forecasts, after one untimed cold one) still fits the deadline; if not, this
//     vehicle and every remaining one get a constant-velocity forecast (last position + k * last
//     displacement) instead, flagged degraded and counted per vehicle. A frame whose compute time
//     exceeds the deadline is a deadline miss (the deadline applies per frame).
//  4. (not timed) Scoring and bookkeeping, then, on the last frame of a sequence, every vehicle
//     is removed (the next sequence is another recording).
// With realtime, frame f starts no earlier than start + f / fps (sleep_until); a frame that starts
// after its own slot has ended is counted in late_frames.
//
// Online scoring: a forecast continues from the vehicle's last observation, stamped o (the
// current frame, or the previous one when that observation arrived late); it predicts frames
// o+1 .. o+H (H = horizon). Whenever a finite observation of that vehicle arrives, stamped t in
// that range, step t-o-1 is scored (once: duplicates are ignored) by its Euclidean error in
// pixels. Only steps whose truth arrives are scored: truth may arrive up to one frame late (a
// shuffled observation); a forecast closes after frame o+H+1, or earlier when its vehicle is
// evicted or its sequence ends. Forecast ADE is the mean error over its scored steps (forecasts
// with none are unscored); FDE is the error of the last step, for forecasts whose last step was
// scored. ade / fde are the means over the forecasts that have them, per vehicle and overall.
// The same scored steps also score a constant-velocity forecast made at the same moment
// (cv_baseline) for comparison.
//
// Memory: every buffer is sized and allocated before Forecaster::Init (once); the arena is one
// heap block of exactly RequiredArenaBytes (or arena_bytes), aligned to 64. Heap allocations are
// counted (alloc_counter.h) from just after Init until the last frame is done, warm-up included.
#ifndef TRAJCAST_FIRMWARE_SIM_SIMULATOR_H_
#define TRAJCAST_FIRMWARE_SIM_SIMULATOR_H_

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "firmware_sim/feed.h"
#include "trajcast/forecaster.h"

namespace trajcast::firmware_sim {

struct SimOptions {
  double fps = 20;                 // replay rate for --realtime; the default deadline is 1e6 / fps
  double deadline_us = 0;          // per-frame compute budget; <= 0: the frame period
  uint32_t max_vehicles = 32;      // runtime capacity
  uint32_t every = 1;              // forecast every K frames
  bool realtime = false;
  uint64_t arena_bytes = 0;        // 0: exactly Forecaster::RequiredArenaBytes
  uint32_t evict_after = 10;       // frames without an accepted observation before removal
  bool degraded_mode = true;       // false: always run the network, however late
  uint32_t warmup_forecasts = 8;   // timed forecasts before the replay (cost estimate)
  bool batch = true;               // one ForecastSelected per frame; false: one Forecast per vehicle
  uint32_t histogram_bins = 40;
};

// A model the runtime rejects, or an arena it cannot use: what() names the runtime's status.
class RuntimeError : public std::runtime_error {
 public:
  RuntimeError(const std::string& what, Status status) : std::runtime_error(what), status_(status) {}
  Status status() const { return status_; }

 private:
  Status status_;
};

inline constexpr size_t kStatusSlots = 32;  // indexed by the Status value
using StatusCounts = std::array<uint64_t, kStatusSlots>;

struct LatencyStats {  // per-frame compute time, microseconds; percentiles are nearest-rank
  double median = 0, p99 = 0, p999 = 0, max = 0, mean = 0, min = 0;
};

struct HistogramBins {
  std::vector<double> edges_us;  // counts.size() + 1 edges, equal bins over [0, max]
  std::vector<uint64_t> counts;
};

struct WorstFrame {
  uint32_t index = 0;  // replay frame
  uint32_t sequence = 0;
  int64_t source_frame = 0;
  double latency_us = 0;
  uint32_t observations = 0, forecasts = 0, degraded = 0;
};

struct ErrorMeans {  // means over forecasts (see the scoring rule above); NaN when count is 0
  double ade = 0, fde = 0;
  uint64_t ade_count = 0, fde_count = 0;
};

struct VehicleResult {
  uint64_t observations = 0;  // observations that arrived (any status)
  uint64_t accepted = 0;      // kOk
  uint64_t refused = 0;       // kCapacityFull
  uint64_t forecasts = 0, degraded = 0;
  ErrorMeans error;           // its forecasts, network and degraded together
};

struct SimResult {
  // what ran
  ModelInfo model;
  uint32_t max_vehicles = 0, every = 0, evict_after = 0;
  double fps = 0, deadline_us = 0;
  bool realtime = false, degraded_mode = true, batch = true;
  uint64_t arena_bytes = 0, arena_required_bytes = 0, arena_used_bytes = 0;
  std::string kernel_path;  // the runtime's kernel path ("avx512", "scalar", ...)

  // volume
  uint32_t frames = 0;
  uint64_t observations = 0;  // delivered to the runtime
  uint64_t forecasts = 0;     // network + degraded
  uint64_t network_forecasts = 0, degraded_forecasts = 0;
  uint32_t vehicles_max = 0;  // most vehicles tracked at once

  // time
  uint64_t deadline_misses = 0, late_frames = 0;
  LatencyStats latency;  // per frame: observe + evict + forecast of one replay frame
  // Per network forecast: in each frame that ran the network, the time spent inside Forecast /
  // ForecastSelected divided by the vehicles those calls ran for.
  LatencyStats forecast_latency;
  uint64_t network_calls = 0;  // Forecast + ForecastSelected calls of the replay
  HistogramBins histogram;
  WorstFrame worst;
  double forecast_cost_estimate_us = 0;  // degraded-mode estimate from the warm-up
  std::vector<double> batch_cost_estimate_us;  // [g-1]: a ForecastSelected of g vehicles (batch mode)
  uint64_t batch_unrequested_forecasts = 0;    // forecasts of vehicles not seen this frame: 0 since
                                               // batch mode names the vehicles (ForecastSelected)
  uint64_t batch_fallback_frames = 0;          // frames whose batch did not fit: single mode
  std::vector<double> frame_latency_us;  // every frame, replay order
  Work work_per_forecast;
  bool work_constant = true;  // every forecast reported the same work

  // memory
  uint64_t heap_allocations_after_init = 0;
  bool allocation_counter_verified = false;  // the positive control ran and counted
  std::string allocation_counter_method;

  // rules and faults
  StatusCounts observe_status{};   // by Status value
  StatusCounts forecast_status{};  // network forecasts that did not return kOk, by status
  StatusCounts remove_status{};
  uint64_t refused_observations = 0, refused_vehicles = 0, evictions = 0, history_restarts = 0;
  uint64_t end_of_sequence_removals = 0;
  uint64_t mirror_mismatches = 0;  // the runtime disagreed with the documented rules (should be 0)
  FaultCounts injected;

  // accuracy
  ErrorMeans all, network, degraded, cv_baseline;
  uint64_t unscored_forecasts = 0;
  std::vector<VehicleResult> vehicles;  // indexed like Feed::vehicles
};

// Runs the whole replay. Throws RuntimeError when the runtime rejects the model or the arena
// (RequiredArenaBytes / Init), std::invalid_argument for bad options (max_vehicles, every or fps
// of 0, a non-finite deadline).
SimResult Simulate(const uint8_t* model, size_t model_size, const Feed& feed, const SimOptions& options);

}  // namespace trajcast::firmware_sim

#endif  // TRAJCAST_FIRMWARE_SIM_SIMULATOR_H_
