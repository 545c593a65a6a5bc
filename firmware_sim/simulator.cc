#include "firmware_sim/simulator.h"

#include <algorithm>
#include <bitset>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "firmware_sim/alloc_counter.h"
#include "formats/model_file.h"

namespace trajcast::firmware_sim {

namespace {

using Clock = std::chrono::steady_clock;
constexpr uint32_t kWarmupVehicle = std::numeric_limits<uint32_t>::max();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

size_t StatusIndex(Status s) {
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

void ConstantVelocity(const Slot& s, uint32_t horizon, float* out) {
  const float dx = s.last_x - s.prev_x, dy = s.last_y - s.prev_y;
  for (uint32_t k = 0; k < horizon; ++k) {
    out[2 * k] = s.last_x + static_cast<float>(k + 1) * dx;
    out[2 * k + 1] = s.last_y + static_cast<float>(k + 1) * dy;
  }
}

double NearestRank(const std::vector<double>& sorted, double p) {
  const double n = static_cast<double>(sorted.size());
  size_t idx = static_cast<size_t>(std::ceil(p * n));
  idx = idx == 0 ? 0 : idx - 1;
  return sorted[std::min(idx, sorted.size() - 1)];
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

}  // namespace

SimResult Simulate(const uint8_t* model, size_t model_size, const Feed& feed, const SimOptions& options) {
  if (options.max_vehicles == 0) throw std::invalid_argument("max_vehicles must be at least 1");
  if (options.every == 0) throw std::invalid_argument("every must be at least 1");
  if (!(options.fps > 0) || !std::isfinite(options.fps)) throw std::invalid_argument("fps must be positive");
  if (!std::isfinite(options.deadline_us)) throw std::invalid_argument("the deadline must be finite");
  if (feed.frames.empty()) throw std::invalid_argument("the feed has no frames");

  SimResult r;
  r.max_vehicles = options.max_vehicles;
  r.every = options.every;
  r.evict_after = options.evict_after;
  r.fps = options.fps;
  r.deadline_us = options.deadline_us > 0 ? options.deadline_us : 1e6 / options.fps;
  r.realtime = options.realtime;
  r.degraded_mode = options.degraded_mode;
  r.injected = feed.injected;
  r.allocation_counter_method = AllocationCounterMethod();
  r.allocation_counter_verified = AllocationCounterSelfTest();

  // ---- everything the replay needs, before Init ----
  size_t required = 0;
  Status st = Forecaster::RequiredArenaBytes(model, model_size, options.max_vehicles, &required);
  if (st != Status::kOk) throw RuntimeError(std::string("the runtime rejects the model: ") + StatusName(st), st);
  r.arena_required_bytes = required;
  r.arena_bytes = options.arena_bytes ? options.arena_bytes : required;
  // The runtime verified the file; this host-side read only sizes the simulator's buffers.
  const formats::ModelSpec spec = formats::ParseModelFile(std::vector<uint8_t>(model, model + model_size));
  const uint32_t alpha = spec.alpha;
  const uint32_t horizon = spec.beta - spec.alpha;
  const size_t out_floats = 2 * static_cast<size_t>(horizon);
  const uint32_t capacity = options.max_vehicles;
  const uint32_t every = options.every;
  const uint32_t ring = (horizon + 2 + every - 1) / every + 1;
  const size_t num_vehicles = feed.vehicles.size();
  const size_t num_frames = feed.frames.size();

  Arena arena(static_cast<size_t>(r.arena_bytes));
  std::vector<Slot> slots(capacity);
  std::vector<uint32_t> free_slots(capacity);
  for (uint32_t i = 0; i < capacity; ++i) free_slots[i] = capacity - 1 - i;
  size_t free_count = capacity;
  std::vector<int32_t> slot_of(num_vehicles, -1);
  std::vector<Pending> pending(static_cast<size_t>(capacity) * ring);
  std::vector<float> predictions(pending.size() * out_floats), cv_predictions(pending.size() * out_floats);
  std::vector<float> frame_out(static_cast<size_t>(capacity) * out_floats);
  std::vector<FrameForecast> frame_forecasts(capacity);
  uint32_t max_arrivals = 0;
  for (const FeedFrame& fr : feed.frames) max_arrivals = std::max(max_arrivals, fr.observation_count);
  std::vector<Status> statuses(std::max<uint32_t>(max_arrivals, 1));
  std::vector<int64_t> latency_ns(num_frames, 0);
  std::vector<uint32_t> forecasts_in_frame(num_frames, 0), degraded_in_frame(num_frames, 0);
  std::vector<uint8_t> refused_once(num_vehicles, 0);
  r.vehicles.resize(num_vehicles);
  std::vector<Accumulator> vehicle_acc(num_vehicles);
  Accumulator acc_all, acc_network, acc_degraded, acc_cv;
  uint64_t mirror_mismatches = 0;

  // ---- Init, once ----
  Forecaster fc;
  st = fc.Init(model, model_size, arena.data, static_cast<size_t>(r.arena_bytes), capacity);
  if (st == Status::kArenaTooSmall) {
    throw RuntimeError("an arena of " + std::to_string(r.arena_bytes) + " bytes is too small: the model needs " +
                           std::to_string(required) + " bytes for " + std::to_string(capacity) +
                           " vehicles (runtime status: " + StatusName(st) + ")",
                       st);
  }
  if (st != Status::kOk) throw RuntimeError(std::string("the runtime rejects the model: ") + StatusName(st), st);
  const AllocationCounts alloc_before = CurrentAllocations();
  r.model = fc.info();
  r.arena_used_bytes = fc.arena_used_bytes();
  r.kernel_path = fc.kernel_path_name();
  const bool shapes_agree = r.model.alpha == alpha && r.model.horizon == horizon;

  // ---- warm-up: cost of one forecast (degraded-mode estimate) and the reference work ----
  Status warmup_status = Status::kOk;
  int64_t estimate_ns = 0;
  Work expected_work;
  if (shapes_agree) {
    for (uint32_t i = 0; i < alpha && warmup_status == Status::kOk; ++i) {
      warmup_status = fc.Observe(kWarmupVehicle, i, 100.0f + 2.0f * static_cast<float>(i), 50.0f);
    }
    // The first forecast is cold (page faults on the weights, empty caches) and is not timed.
    const uint32_t n = std::max<uint32_t>(options.warmup_forecasts, 1) + 1;
    for (uint32_t i = 0; i < n && warmup_status == Status::kOk; ++i) {
      const auto t0 = Clock::now();
      warmup_status = fc.Forecast(kWarmupVehicle, frame_out.data(), out_floats);
      const int64_t ns = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
      if (i > 0) estimate_ns = std::max(estimate_ns, ns);
    }
    expected_work = fc.last_work();
    if (warmup_status == Status::kOk) warmup_status = fc.Remove(kWarmupVehicle);
  }
  r.forecast_cost_estimate_us = static_cast<double>(estimate_ns) / 1e3;
  r.work_per_forecast = expected_work;

  // ---- the replay ----
  const int64_t budget_ns = static_cast<int64_t>(r.deadline_us * 1e3);
  const auto period = std::chrono::duration<double>(1.0 / options.fps);
  const auto replay_start = Clock::now();
  uint32_t rotate = 0;

  auto close_pending = [&](Slot& s, size_t slot_index) {
    const size_t p_index = slot_index * ring + s.head;
    const Pending& p = pending[p_index];
    if (p.scored > 0) {
      const double n = static_cast<double>(p.scored);
      const double ade = p.error_sum / n;
      acc_all.Add(ade, p.final_error);
      (p.degraded ? acc_degraded : acc_network).Add(ade, p.final_error);
      acc_cv.Add(p.cv_error_sum / n, p.cv_final_error);
      vehicle_acc[s.vehicle].Add(ade, p.final_error);
    } else {
      ++r.unscored_forecasts;
    }
    s.head = (s.head + 1) % ring;
    --s.count;
  };
  auto release_slot = [&](Slot& s, size_t slot_index) {
    while (s.count > 0) close_pending(s, slot_index);
    slot_of[s.vehicle] = -1;
    s.active = s.leaving = false;
    free_slots[free_count++] = static_cast<uint32_t>(slot_index);
  };

  for (size_t f = 0; shapes_agree && warmup_status == Status::kOk && f < num_frames; ++f) {
    const FeedFrame& frame = feed.frames[f];
    const auto frame_index = static_cast<uint32_t>(f);
    if (options.realtime) {
      const auto scheduled = replay_start + std::chrono::duration_cast<Clock::duration>(period * static_cast<double>(f));
      const auto now = Clock::now();
      if (now < scheduled) {
        std::this_thread::sleep_until(scheduled);
      } else if (now > scheduled + std::chrono::duration_cast<Clock::duration>(period)) {
        ++r.late_frames;
      }
    }

    // ===== timed: what the ECU does in this frame =====
    const auto t0 = Clock::now();
    const FeedObservation* arrivals = feed.observations.data() + frame.first_observation;
    uint32_t tracked = 0;
    for (uint32_t i = 0; i < frame.observation_count; ++i) {
      const FeedObservation& o = arrivals[i];
      const Status s = fc.Observe(o.vehicle, o.frame, o.x, o.y);
      statuses[i] = s;
      if (s == Status::kOk) {
        int32_t si = slot_of[o.vehicle];
        if (si < 0) {
          if (free_count == 0) {  // the runtime took a vehicle the simulator has no room for
            ++mirror_mismatches;
            continue;
          }
          si = static_cast<int32_t>(free_slots[--free_count]);
          Slot& slot = slots[static_cast<size_t>(si)];
          slot = Slot();
          slot.active = true;
          slot.vehicle = o.vehicle;
          slot.run = 1;
          slot.last_x = slot.prev_x = o.x, slot.last_y = slot.prev_y = o.y;
          slot.last_frame = o.frame;
          slot.accepted_in = frame_index;
          slot_of[o.vehicle] = si;
        } else {
          Slot& slot = slots[static_cast<size_t>(si)];
          if (o.frame == slot.last_frame + 1) {
            ++slot.run;
            slot.prev_x = slot.last_x, slot.prev_y = slot.last_y;
          } else {  // a gap: the runtime restarts the history
            slot.run = 1;
            slot.prev_x = o.x, slot.prev_y = o.y;
            ++r.history_restarts;
          }
          slot.last_x = o.x, slot.last_y = o.y;
          slot.last_frame = o.frame;
          slot.accepted_in = frame_index;
        }
      } else if (s == Status::kCapacityFull) {
        ++r.refused_observations;
        ++r.vehicles[o.vehicle].refused;
        if (!refused_once[o.vehicle]) refused_once[o.vehicle] = 1, ++r.refused_vehicles;
      }
    }
    for (uint32_t si = 0; si < capacity; ++si) {
      Slot& slot = slots[si];
      if (!slot.active) continue;
      ++tracked;
      if (options.evict_after > 0 && frame_index - slot.last_frame >= options.evict_after) {
        ++r.remove_status[StatusIndex(fc.Remove(slot.vehicle))];
        ++r.evictions;
        slot.active = false;
        slot.leaving = true;
      }
    }
    uint32_t n_forecasts = 0, n_degraded = 0;
    if (frame_index % every == 0) {
      const uint32_t start = rotate++ % capacity;
      bool degrade = false;
      for (uint32_t j = 0; j < capacity; ++j) {
        const uint32_t si = (start + j) % capacity;
        const Slot& slot = slots[si];
        if (!slot.active) continue;
        const bool ready = fc.IsReady(slot.vehicle);
        if (ready != (slot.run >= alpha)) ++mirror_mismatches;
        // Only vehicles seen in this frame: a forecast continues from the last observation, so
        // an unseen vehicle's previous forecast still stands.
        if (!ready || slot.accepted_in != frame_index) continue;
        if (options.degraded_mode && !degrade) {
          const int64_t elapsed = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
          degrade = elapsed + estimate_ns > budget_ns;
        }
        float* out = frame_out.data() + static_cast<size_t>(n_forecasts) * out_floats;
        if (!degrade) {
          const Status s = fc.Forecast(slot.vehicle, out, out_floats);
          if (s != Status::kOk) {
            ++r.forecast_status[StatusIndex(s)];
            continue;
          }
          const Work& w = fc.last_work();
          if (w.multiply_adds != expected_work.multiply_adds || w.kernel_calls != expected_work.kernel_calls ||
              w.network_calls != expected_work.network_calls) {
            r.work_constant = false;
          }
        } else {
          ConstantVelocity(slot, horizon, out);
          ++n_degraded;
        }
        frame_forecasts[n_forecasts++] = FrameForecast{si, degrade};
      }
    }
    const int64_t ns = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
    // ===== end of the timed part =====

    latency_ns[f] = ns;
    if (ns > budget_ns) ++r.deadline_misses;
    forecasts_in_frame[f] = n_forecasts;
    degraded_in_frame[f] = n_degraded;
    r.vehicles_max = std::max(r.vehicles_max, tracked);
    r.observations += frame.observation_count;

    // Truth that arrived in this frame scores the pending forecasts of its vehicle.
    for (uint32_t i = 0; i < frame.observation_count; ++i) {
      const FeedObservation& o = arrivals[i];
      VehicleResult& vr = r.vehicles[o.vehicle];
      ++vr.observations;
      ++r.observe_status[StatusIndex(statuses[i])];
      if (statuses[i] == Status::kOk) ++vr.accepted;
      const int32_t si = slot_of[o.vehicle];
      if (si < 0 || !std::isfinite(o.x) || !std::isfinite(o.y)) continue;
      Slot& slot = slots[static_cast<size_t>(si)];
      for (uint32_t k = 0; k < slot.count; ++k) {
        const size_t p_index = static_cast<size_t>(si) * ring + (slot.head + k) % ring;
        Pending& p = pending[p_index];
        if (o.frame <= p.origin || o.frame - p.origin > horizon) continue;
        const uint32_t step = o.frame - p.origin - 1;
        if (p.done[step]) continue;
        p.done[step] = true;
        const float* pred = predictions.data() + p_index * out_floats + 2 * step;
        const float* cv = cv_predictions.data() + p_index * out_floats + 2 * step;
        const double e = std::hypot(static_cast<double>(pred[0]) - o.x, static_cast<double>(pred[1]) - o.y);
        const double e_cv = std::hypot(static_cast<double>(cv[0]) - o.x, static_cast<double>(cv[1]) - o.y);
        p.error_sum += e, p.cv_error_sum += e_cv;
        ++p.scored;
        if (step + 1 == horizon) p.final_error = e, p.cv_final_error = e_cv;
      }
    }
    // Forecasts whose future has passed (one frame of grace for late truth), and evicted vehicles.
    for (uint32_t si = 0; si < capacity; ++si) {
      Slot& slot = slots[si];
      if (slot.leaving) {
        release_slot(slot, si);
        continue;
      }
      while (slot.active && slot.count > 0 &&
             pending[static_cast<size_t>(si) * ring + slot.head].origin + horizon + 1 <= frame_index) {
        close_pending(slot, si);
      }
    }
    // This frame's forecasts start waiting for their future.
    for (uint32_t n = 0; n < n_forecasts; ++n) {
      const FrameForecast& ff = frame_forecasts[n];
      Slot& slot = slots[ff.slot];
      if (slot.count == ring) close_pending(slot, ff.slot);  // cannot happen with ring's size
      const size_t p_index = static_cast<size_t>(ff.slot) * ring + (slot.head + slot.count) % ring;
      ++slot.count;
      Pending& p = pending[p_index];
      p = Pending();
      p.origin = slot.last_frame;  // the forecast continues from the last observation
      p.degraded = ff.degraded;
      std::copy_n(frame_out.data() + static_cast<size_t>(n) * out_floats, out_floats,
                  predictions.data() + p_index * out_floats);
      ConstantVelocity(slot, horizon, cv_predictions.data() + p_index * out_floats);
      VehicleResult& vr = r.vehicles[slot.vehicle];
      ++vr.forecasts;
      if (ff.degraded) ++vr.degraded;
    }
    r.network_forecasts += n_forecasts - n_degraded;
    r.degraded_forecasts += n_degraded;
    // End of a recording: nobody carries over into the next sequence.
    if (frame.last_of_sequence) {
      for (uint32_t si = 0; si < capacity; ++si) {
        Slot& slot = slots[si];
        if (!slot.active) continue;
        ++r.remove_status[StatusIndex(fc.Remove(slot.vehicle))];
        ++r.end_of_sequence_removals;
        release_slot(slot, si);
      }
    }
    ++r.frames;
  }
  const AllocationCounts alloc_after = CurrentAllocations();
  r.heap_allocations_after_init = AllocationsBetween(alloc_before, alloc_after);

  if (!shapes_agree) {
    throw RuntimeError("the runtime and the model file disagree on alpha/horizon", Status::kModelBadShape);
  }
  if (warmup_status != Status::kOk) {
    throw RuntimeError(std::string("the warm-up forecast failed: ") + StatusName(warmup_status), warmup_status);
  }

  // ---- figures (allocation allowed again) ----
  r.forecasts = r.network_forecasts + r.degraded_forecasts;
  r.mirror_mismatches = mirror_mismatches;
  r.frame_latency_us.resize(num_frames);
  for (size_t f = 0; f < num_frames; ++f) r.frame_latency_us[f] = static_cast<double>(latency_ns[f]) / 1e3;
  std::vector<double> sorted = r.frame_latency_us;
  std::sort(sorted.begin(), sorted.end());
  r.latency.median = NearestRank(sorted, 0.5);
  r.latency.p99 = NearestRank(sorted, 0.99);
  r.latency.p999 = NearestRank(sorted, 0.999);
  r.latency.max = sorted.back();
  r.latency.min = sorted.front();
  double sum = 0;
  for (double v : sorted) sum += v;
  r.latency.mean = sum / static_cast<double>(sorted.size());

  const uint32_t bins = std::max<uint32_t>(options.histogram_bins, 1);
  const double width = r.latency.max > 0 ? r.latency.max / bins : 1.0;
  r.histogram.edges_us.resize(bins + 1);
  for (uint32_t b = 0; b <= bins; ++b) r.histogram.edges_us[b] = width * b;
  r.histogram.counts.assign(bins, 0);
  for (double v : r.frame_latency_us) {
    ++r.histogram.counts[std::min<size_t>(bins - 1, static_cast<size_t>(v / width))];
  }

  const size_t worst = static_cast<size_t>(
      std::max_element(latency_ns.begin(), latency_ns.end()) - latency_ns.begin());
  r.worst.index = static_cast<uint32_t>(worst);
  r.worst.sequence = feed.frames[worst].sequence;
  r.worst.source_frame = feed.frames[worst].source_frame;
  r.worst.latency_us = r.frame_latency_us[worst];
  r.worst.observations = feed.frames[worst].observation_count;
  r.worst.forecasts = forecasts_in_frame[worst];
  r.worst.degraded = degraded_in_frame[worst];

  r.all = acc_all.Means();
  r.network = acc_network.Means();
  r.degraded = acc_degraded.Means();
  r.cv_baseline = acc_cv.Means();
  for (size_t v = 0; v < num_vehicles; ++v) r.vehicles[v].error = vehicle_acc[v].Means();
  return r;
}

}  // namespace trajcast::firmware_sim
