// long: the Replay class is the ECU's frame loop and the state its steps share (slots, pending
// forecasts, timing); split across files its members would only trade one file for a header and
// two definitions files. Simulate() below is the entry point.
#include "firmware_sim/simulator.h"

#include <algorithm>
#include <bitset>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "firmware_sim/replay_state.h"
#include "host/alloc_counter.h"
#include "trajcast/extrapolate.h"

namespace trajcast::firmware_sim {

namespace {

using host::AllocationCounterMethod;
using host::AllocationCounterSelfTest;
using host::AllocationCounts;
using host::AllocationsBetween;
using host::CurrentAllocations;
using Clock = std::chrono::steady_clock;
constexpr uint32_t kWarmupVehicle = std::numeric_limits<uint32_t>::max();
using namespace replay;  // NOLINT: the replay's own pieces (replay_state.h)

// The replay's state and its per-frame steps. Every buffer is sized in the constructor, before
// Forecaster::Init, so that nothing in a frame allocates (the simulator holds itself to the
// runtime's rule, or its allocation count would prove nothing).
class Replay {
 public:
  Replay(const Feed& feed, const SimOptions& options, uint32_t alpha, uint32_t horizon, SimResult* r)
      : feed_(feed), options_(options), r_(*r), alpha_(alpha), horizon_(horizon),
        out_floats_(2 * static_cast<size_t>(horizon)), capacity_(options.max_vehicles),
        ring_((horizon + 2 + options.every - 1) / options.every + 1), slots_(capacity_), free_slots_(capacity_),
        free_count_(capacity_), slot_of_(feed.vehicles.size(), -1), pending_(size_t{capacity_} * ring_),
        predictions_(pending_.size() * out_floats_), cv_predictions_(pending_.size() * out_floats_),
        frame_out_(size_t{capacity_} * out_floats_), frame_forecasts_(capacity_), entries_(capacity_),
        batch_out_(size_t{capacity_} * out_floats_), due_(capacity_), due_slot_(capacity_), group_cost_ns_(size_t{capacity_} + 1, 0),
        warmup_ns_(std::max<uint32_t>(options.warmup_forecasts, 1) + 1, 0), network_ns_(feed.frames.size(), 0), network_vehicles_(feed.frames.size(), 0),
        latency_ns_(feed.frames.size(), 0), forecasts_in_frame_(feed.frames.size(), 0),
        degraded_in_frame_(feed.frames.size(), 0), refused_once_(feed.vehicles.size(), 0),
        vehicle_acc_(feed.vehicles.size()) {
    for (uint32_t i = 0; i < capacity_; ++i) free_slots_[i] = capacity_ - 1 - i;
    uint32_t max_arrivals = 0;
    for (const FeedFrame& fr : feed.frames) max_arrivals = std::max(max_arrivals, fr.observation_count);
    statuses_.resize(std::max<uint32_t>(max_arrivals, 1));
    r_.vehicles.resize(feed.vehicles.size());
  }

  // The degraded mode's cost estimates and the work every forecast must match. The first call of
  // each kind is cold (page faults on the weights, empty caches) and is not timed. Batch mode
  // also times ForecastSelected of 1 .. batch warm-up vehicles (one estimate per group size).
  Status WarmUp(Forecaster& fc) {
    batch_ = options_.batch ? std::max<uint32_t>(1, std::min(fc.info().batch_capacity, capacity_)) : 1;
    box_ = fc.info().input_channels == 4;
    const uint32_t n = std::max<uint32_t>(options_.warmup_forecasts, 1) + 1;
    Status st = Status::kOk;
    for (uint32_t g = 1; g <= batch_ && st == Status::kOk; ++g) {
      const uint32_t id = kWarmupVehicle - (g - 1);
      for (uint32_t i = 0; i < alpha_ && st == Status::kOk; ++i) {
        const float x = 100.0f + 2.0f * static_cast<float>(i) + static_cast<float>(g);
        st = box_ ? fc.ObserveBox(id, i, x, 50.0f, 40.0f, 30.0f) : fc.Observe(id, i, x, 50.0f);
      }
      for (uint32_t i = 0; g == 1 && i < n && st == Status::kOk; ++i) {
        const auto t0 = Clock::now();
        st = fc.Forecast(id, frame_out_.data(), out_floats_);
        warmup_ns_[i] = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
        expected_work_ = fc.last_work();
      }
      if (g == 1) estimate_ns_ = MedianOfTimed();
      due_[g - 1] = id;
      for (uint32_t i = 0; options_.batch && i < n && st == Status::kOk; ++i) {
        const auto t0 = Clock::now();
        st = fc.ForecastSelected(due_.data(), g, entries_.data(), entries_.size(), batch_out_.data(), batch_out_.size());
        warmup_ns_[i] = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
        for (size_t k = 0; k < g && st == Status::kOk; ++k) st = entries_[k].status;
      }
      if (options_.batch) group_cost_ns_[g] = MedianOfTimed();
      group_cost_ns_[g] = std::max(group_cost_ns_[g], group_cost_ns_[g - 1]);  // never cheaper for more
    }
    for (uint32_t g = 1; g <= batch_ && st == Status::kOk; ++g) st = fc.Remove(kWarmupVehicle - (g - 1));
    r_.forecast_cost_estimate_us = static_cast<double>(estimate_ns_) / 1e3;
    r_.work_per_forecast = expected_work_;
    return st;
  }

  // The median of the timed warm-up calls (warmup_ns_[0] is the untimed cold one): the maximum
  // would make one preempted call on a shared machine degrade the whole replay.
  int64_t MedianOfTimed() {
    std::sort(warmup_ns_.begin() + 1, warmup_ns_.end());
    return warmup_ns_[1 + (warmup_ns_.size() - 2) / 2];
  }

  void Run(Forecaster& fc) {
    const int64_t budget_ns = static_cast<int64_t>(r_.deadline_us * 1e3);
    const auto period = std::chrono::duration<double>(1.0 / options_.fps);
    const auto replay_start = Clock::now();
    for (size_t f = 0; f < feed_.frames.size(); ++f) {
      const FeedFrame& frame = feed_.frames[f];
      const auto frame_index = static_cast<uint32_t>(f);
      if (options_.realtime) PaceTo(replay_start + std::chrono::duration_cast<Clock::duration>(period * double(f)), period);

      // ===== timed: what the ECU does in this frame =====
      const auto t0 = Clock::now();
      const FeedObservation* arrivals = feed_.observations.data() + frame.first_observation;
      ObserveArrivals(fc, arrivals, frame.observation_count, frame_index);
      const uint32_t tracked = EvictSilent(fc, frame_index);
      uint32_t n_forecasts = 0, n_degraded = 0;
      network_ns_now_ = 0, network_vehicles_now_ = 0;
      if (frame_index % options_.every == 0) {
        if (options_.batch) {
          ForecastBatch(fc, frame_index, t0, budget_ns, &n_forecasts, &n_degraded);
        } else {
          ForecastReady(fc, frame_index, t0, budget_ns, true, &n_forecasts, &n_degraded);
        }
      }
      const int64_t ns = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
      // ===== end of the timed part =====

      latency_ns_[f] = ns;
      if (ns > budget_ns) ++r_.deadline_misses;
      forecasts_in_frame_[f] = n_forecasts;
      network_ns_[f] = network_ns_now_;
      network_vehicles_[f] = network_vehicles_now_;
      degraded_in_frame_[f] = n_degraded;
      r_.vehicles_max = std::max(r_.vehicles_max, tracked);
      r_.observations += frame.observation_count;
      ScoreArrivals(arrivals, frame.observation_count);
      ClosePassed(frame_index);
      QueueForecasts(n_forecasts);
      r_.network_forecasts += n_forecasts - n_degraded;
      r_.degraded_forecasts += n_degraded;
      if (frame.last_of_sequence) EndSequence(fc);  // nobody carries over into the next recording
      ++r_.frames;
    }
  }

  // The untimed summary: percentiles, histogram, worst frame, error means (allocation allowed).
  void Summarise() {
    const size_t num_frames = feed_.frames.size();
    r_.forecasts = r_.network_forecasts + r_.degraded_forecasts;
    r_.mirror_mismatches = mirror_mismatches_;
    r_.frame_latency_us.resize(num_frames);
    for (size_t f = 0; f < num_frames; ++f) r_.frame_latency_us[f] = static_cast<double>(latency_ns_[f]) / 1e3;
    r_.latency = Stats(r_.frame_latency_us);
    std::vector<double> per_forecast;
    for (size_t f = 0; f < num_frames; ++f) {
      if (network_vehicles_[f] == 0) continue;
      per_forecast.push_back(static_cast<double>(network_ns_[f]) / 1e3 / static_cast<double>(network_vehicles_[f]));
    }
    r_.forecast_latency = Stats(per_forecast);
    for (uint32_t g = 1; options_.batch && g <= batch_; ++g) {
      r_.batch_cost_estimate_us.push_back(static_cast<double>(group_cost_ns_[g]) / 1e3);
    }

    const uint32_t bins = std::max<uint32_t>(options_.histogram_bins, 1);
    const double width = r_.latency.max > 0 ? r_.latency.max / bins : 1.0;
    r_.histogram.edges_us.resize(bins + 1);
    for (uint32_t b = 0; b <= bins; ++b) r_.histogram.edges_us[b] = width * b;
    r_.histogram.counts.assign(bins, 0);
    for (double v : r_.frame_latency_us) ++r_.histogram.counts[std::min<size_t>(bins - 1, static_cast<size_t>(v / width))];

    const auto worst = static_cast<size_t>(std::max_element(latency_ns_.begin(), latency_ns_.end()) - latency_ns_.begin());
    r_.worst.index = static_cast<uint32_t>(worst);
    r_.worst.sequence = feed_.frames[worst].sequence;
    r_.worst.source_frame = feed_.frames[worst].source_frame;
    r_.worst.latency_us = r_.frame_latency_us[worst];
    r_.worst.observations = feed_.frames[worst].observation_count;
    r_.worst.forecasts = forecasts_in_frame_[worst];
    r_.worst.degraded = degraded_in_frame_[worst];

    r_.all = acc_all_.Means();
    r_.network = acc_network_.Means();
    r_.degraded = acc_degraded_.Means();
    r_.cv_baseline = acc_cv_.Means();
    for (size_t v = 0; v < feed_.vehicles.size(); ++v) r_.vehicles[v].error = vehicle_acc_[v].Means();
  }

 private:
  void PaceTo(Clock::time_point scheduled, std::chrono::duration<double> period) {
    const auto now = Clock::now();
    if (now < scheduled) {
      std::this_thread::sleep_until(scheduled);
    } else if (now > scheduled + std::chrono::duration_cast<Clock::duration>(period)) {
      ++r_.late_frames;
    }
  }

  // Observations into the runtime; the simulator mirrors what the runtime accepted.
  void ObserveArrivals(Forecaster& fc, const FeedObservation* arrivals, uint32_t count, uint32_t frame_index) {
    for (uint32_t i = 0; i < count; ++i) {
      const FeedObservation& o = arrivals[i];
      // A box-input model takes the box size with every observation.
      const Status s = box_ ? fc.ObserveBox(o.vehicle, o.frame, o.x, o.y, o.w, o.h) : fc.Observe(o.vehicle, o.frame, o.x, o.y);
      statuses_[i] = s;
      if (s == Status::kOk) {
        Mirror(o, frame_index);
      } else if (s == Status::kCapacityFull) {
        ++r_.refused_observations;
        ++r_.vehicles[o.vehicle].refused;
        if (!refused_once_[o.vehicle]) refused_once_[o.vehicle] = 1, ++r_.refused_vehicles;
      }
    }
  }

  void Mirror(const FeedObservation& o, uint32_t frame_index) {
    int32_t si = slot_of_[o.vehicle];
    if (si < 0) {
      if (free_count_ == 0) {  // the runtime took a vehicle the simulator has no room for
        ++mirror_mismatches_;
        return;
      }
      si = static_cast<int32_t>(free_slots_[--free_count_]);
      Slot& slot = slots_[static_cast<size_t>(si)];
      slot = Slot();
      slot.active = true;
      slot.vehicle = o.vehicle;
      slot.run = 1;
      slot.last_x = slot.prev_x = o.x, slot.last_y = slot.prev_y = o.y;
      slot.last_frame = o.frame;
      slot.accepted_in = frame_index;
      slot_of_[o.vehicle] = si;
      return;
    }
    Slot& slot = slots_[static_cast<size_t>(si)];
    if (o.frame == slot.last_frame + 1) {
      ++slot.run;
      slot.prev_x = slot.last_x, slot.prev_y = slot.last_y;
    } else {  // a gap: the runtime restarts the history
      slot.run = 1;
      slot.prev_x = o.x, slot.prev_y = o.y;
      ++r_.history_restarts;
    }
    slot.last_x = o.x, slot.last_y = o.y;
    slot.last_frame = o.frame;
    slot.accepted_in = frame_index;
  }

  // Removes vehicles without an accepted observation for evict_after frames; returns how many
  // were tracked at the start of the frame's eviction pass.
  uint32_t EvictSilent(Forecaster& fc, uint32_t frame_index) {
    uint32_t tracked = 0;
    for (Slot& slot : slots_) {
      if (!slot.active) continue;
      ++tracked;
      if (options_.evict_after > 0 && frame_index - slot.last_frame >= options_.evict_after) {
        ++r_.remove_status[StatusIndex(fc.Remove(slot.vehicle))];
        ++r_.evictions;
        slot.active = false;
        slot.leaving = true;
      }
    }
    return tracked;
  }

  // A forecast for every ready vehicle seen in this frame, starting at a rotating slot so that
  // degradation is shared fairly; once the budget cannot hold one more network forecast, the
  // rest of the frame degrades to constant velocity.
  void ForecastReady(Forecaster& fc, uint32_t frame_index, Clock::time_point t0, int64_t budget_ns,
                     bool check_mirror, uint32_t* n_forecasts, uint32_t* n_degraded) {
    const uint32_t start = rotate_++ % capacity_;
    bool degrade = false;
    for (uint32_t j = 0; j < capacity_; ++j) {
      const uint32_t si = (start + j) % capacity_;
      const Slot& slot = slots_[si];
      if (!slot.active) continue;
      const bool ready = fc.IsReady(slot.vehicle);
      if (check_mirror && ready != (slot.run >= alpha_)) ++mirror_mismatches_;
      // Only vehicles seen in this frame: a forecast continues from the last observation, so
      // an unseen vehicle's previous forecast still stands.
      if (!ready || slot.accepted_in != frame_index) continue;
      if (options_.degraded_mode && !degrade) {
        const int64_t elapsed = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
        degrade = elapsed + estimate_ns_ > budget_ns;
      }
      float* out = frame_out_.data() + static_cast<size_t>(*n_forecasts) * out_floats_;
      if (!degrade) {
        const auto n0 = Clock::now();
        const Status s = fc.Forecast(slot.vehicle, out, out_floats_);
        network_ns_now_ += std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - n0).count();
        ++network_vehicles_now_;
        ++r_.network_calls;
        if (s != Status::kOk) {
          ++r_.forecast_status[StatusIndex(s)];
          continue;
        }
        const Work& w = fc.last_work();
        if (w.multiply_adds != expected_work_.multiply_adds || w.kernel_calls != expected_work_.kernel_calls ||
            w.network_calls != expected_work_.network_calls) {
          r_.work_constant = false;
        }
      } else {
        ConstantVelocity(slot, horizon_, out);
        ++*n_degraded;
      }
      frame_forecasts_[(*n_forecasts)++] = FrameForecast{si, degrade};
    }
  }

  // Batch mode: one ForecastSelected of the ready vehicles seen in this frame when its estimated
  // cost fits the frame's budget; when it does not, single mode with per-vehicle degradation.
  void ForecastBatch(Forecaster& fc, uint32_t frame_index, Clock::time_point t0, int64_t budget_ns,
                     uint32_t* n_forecasts, uint32_t* n_degraded) {
    uint32_t wanted = 0;
    for (uint32_t si = 0; si < capacity_; ++si) {
      const Slot& slot = slots_[si];
      if (!slot.active) continue;
      const bool ready = fc.IsReady(slot.vehicle);
      if (ready != (slot.run >= alpha_)) ++mirror_mismatches_;
      if (ready && slot.accepted_in == frame_index) {
        due_[wanted] = slot.vehicle;
        due_slot_[wanted++] = si;
      }
    }
    if (wanted == 0) return;
    if (options_.degraded_mode) {
      const int64_t elapsed = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
      const int64_t cost = static_cast<int64_t>(wanted / batch_) * group_cost_ns_[batch_] + group_cost_ns_[wanted % batch_];
      if (elapsed + cost > budget_ns) {
        ++r_.batch_fallback_frames;
        ForecastReady(fc, frame_index, t0, budget_ns, false, n_forecasts, n_degraded);
        return;
      }
    }
    const auto n0 = Clock::now();
    const Status st = fc.ForecastSelected(due_.data(), wanted, entries_.data(), entries_.size(), batch_out_.data(),
                                          batch_out_.size());
    network_ns_now_ += std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - n0).count();
    network_vehicles_now_ += wanted;
    ++r_.network_calls;
    if (st != Status::kOk) {  // the buffers hold max_vehicles forecasts: should not happen
      ++r_.forecast_status[StatusIndex(st)];
      return;
    }
    const Work& w = fc.last_work();
    if (w.multiply_adds != expected_work_.multiply_adds * wanted || w.kernel_calls != expected_work_.kernel_calls * wanted ||
        w.network_calls != expected_work_.network_calls * wanted) {
      r_.work_constant = false;
    }
    for (uint32_t k = 0; k < wanted; ++k) {
      const ForecastEntry& e = entries_[k];
      if (e.status != Status::kOk) {
        ++r_.forecast_status[StatusIndex(e.status)];
        continue;
      }
      std::copy_n(batch_out_.data() + e.output_offset, out_floats_,
                  frame_out_.data() + static_cast<size_t>(*n_forecasts) * out_floats_);
      frame_forecasts_[(*n_forecasts)++] = FrameForecast{due_slot_[k], false};
    }
  }

  // Truth that arrived in this frame scores the pending forecasts of its vehicle.
  void ScoreArrivals(const FeedObservation* arrivals, uint32_t count) {
    for (uint32_t i = 0; i < count; ++i) {
      const FeedObservation& o = arrivals[i];
      VehicleResult& vr = r_.vehicles[o.vehicle];
      ++vr.observations;
      ++r_.observe_status[StatusIndex(statuses_[i])];
      if (statuses_[i] == Status::kOk) ++vr.accepted;
      const int32_t si = slot_of_[o.vehicle];
      if (si < 0 || !std::isfinite(o.x) || !std::isfinite(o.y)) continue;
      Slot& slot = slots_[static_cast<size_t>(si)];
      for (uint32_t k = 0; k < slot.count; ++k) {
        const size_t p_index = static_cast<size_t>(si) * ring_ + (slot.head + k) % ring_;
        Pending& p = pending_[p_index];
        if (o.frame <= p.origin || o.frame - p.origin > horizon_) continue;
        const uint32_t step = o.frame - p.origin - 1;
        if (p.done[step]) continue;
        p.done[step] = true;
        const float* pred = predictions_.data() + p_index * out_floats_ + 2 * step;
        const float* cv = cv_predictions_.data() + p_index * out_floats_ + 2 * step;
        const double e = std::hypot(static_cast<double>(pred[0]) - o.x, static_cast<double>(pred[1]) - o.y);
        const double e_cv = std::hypot(static_cast<double>(cv[0]) - o.x, static_cast<double>(cv[1]) - o.y);
        p.error_sum += e, p.cv_error_sum += e_cv;
        ++p.scored;
        if (step + 1 == horizon_) p.final_error = e, p.cv_final_error = e_cv;
      }
    }
  }

  // Forecasts whose future has passed (one frame of grace for late truth), and evicted vehicles.
  void ClosePassed(uint32_t frame_index) {
    for (uint32_t si = 0; si < capacity_; ++si) {
      Slot& slot = slots_[si];
      if (slot.leaving) {
        ReleaseSlot(slot, si);
        continue;
      }
      while (slot.active && slot.count > 0 &&
             pending_[static_cast<size_t>(si) * ring_ + slot.head].origin + horizon_ + 1 <= frame_index) {
        ClosePending(slot, si);
      }
    }
  }

  // This frame's forecasts start waiting for their future.
  void QueueForecasts(uint32_t n_forecasts) {
    for (uint32_t n = 0; n < n_forecasts; ++n) {
      const FrameForecast& ff = frame_forecasts_[n];
      Slot& slot = slots_[ff.slot];
      if (slot.count == ring_) ClosePending(slot, ff.slot);  // cannot happen with ring_'s size
      const size_t p_index = static_cast<size_t>(ff.slot) * ring_ + (slot.head + slot.count) % ring_;
      ++slot.count;
      Pending& p = pending_[p_index];
      p = Pending();
      p.origin = slot.last_frame;  // the forecast continues from the last observation
      p.degraded = ff.degraded;
      std::copy_n(frame_out_.data() + static_cast<size_t>(n) * out_floats_, out_floats_,
                  predictions_.data() + p_index * out_floats_);
      ConstantVelocity(slot, horizon_, cv_predictions_.data() + p_index * out_floats_);
      VehicleResult& vr = r_.vehicles[slot.vehicle];
      ++vr.forecasts;
      if (ff.degraded) ++vr.degraded;
    }
  }

  void EndSequence(Forecaster& fc) {
    for (uint32_t si = 0; si < capacity_; ++si) {
      Slot& slot = slots_[si];
      if (!slot.active) continue;
      ++r_.remove_status[StatusIndex(fc.Remove(slot.vehicle))];
      ++r_.end_of_sequence_removals;
      ReleaseSlot(slot, si);
    }
  }

  void ClosePending(Slot& s, size_t slot_index) {
    const Pending& p = pending_[slot_index * ring_ + s.head];
    if (p.scored > 0) {
      const double n = static_cast<double>(p.scored);
      const double ade = p.error_sum / n;
      acc_all_.Add(ade, p.final_error);
      (p.degraded ? acc_degraded_ : acc_network_).Add(ade, p.final_error);
      acc_cv_.Add(p.cv_error_sum / n, p.cv_final_error);
      vehicle_acc_[s.vehicle].Add(ade, p.final_error);
    } else {
      ++r_.unscored_forecasts;
    }
    s.head = (s.head + 1) % ring_;
    --s.count;
  }

  void ReleaseSlot(Slot& s, size_t slot_index) {
    while (s.count > 0) ClosePending(s, slot_index);
    slot_of_[s.vehicle] = -1;
    s.active = s.leaving = false;
    free_slots_[free_count_++] = static_cast<uint32_t>(slot_index);
  }

  const Feed& feed_;
  const SimOptions& options_;
  SimResult& r_;
  const uint32_t alpha_, horizon_;
  const size_t out_floats_;
  const uint32_t capacity_;
  const uint32_t ring_;  // pending forecasts per vehicle: enough for horizon + 2 frames of them
  std::vector<Slot> slots_;
  std::vector<uint32_t> free_slots_;
  size_t free_count_;
  std::vector<int32_t> slot_of_;  // feed vehicle -> slot, -1 when not tracked
  std::vector<Pending> pending_;  // [capacity][ring]
  std::vector<float> predictions_, cv_predictions_;  // [capacity][ring][horizon][2]
  std::vector<float> frame_out_;                     // [capacity][horizon][2], this frame's forecasts
  std::vector<FrameForecast> frame_forecasts_;
  std::vector<ForecastEntry> entries_;  // [capacity], ForecastSelected's answers
  std::vector<float> batch_out_;        // [capacity][horizon][2], ForecastSelected's outputs
  std::vector<uint32_t> due_;           // [capacity]: the vehicles due in this frame (batch mode)
  std::vector<uint32_t> due_slot_;      // [capacity]: their simulator slots
  std::vector<int64_t> group_cost_ns_;  // [g]: estimated cost of a ForecastSelected of g vehicles
  std::vector<int64_t> warmup_ns_;      // one group size's timed warm-up calls
  std::vector<int64_t> network_ns_;     // per frame: time inside Forecast / ForecastSelected
  std::vector<uint32_t> network_vehicles_;  // per frame: vehicles those calls ran for
  int64_t network_ns_now_ = 0;
  uint32_t network_vehicles_now_ = 0;
  uint32_t batch_ = 1;  // the runtime's group size (the model's batch_capacity, at most capacity)
  bool box_ = false;    // the model takes box sizes: observations go through ObserveBox
  std::vector<Status> statuses_;  // this frame's Observe answers
  std::vector<int64_t> latency_ns_;
  std::vector<uint32_t> forecasts_in_frame_, degraded_in_frame_;
  std::vector<uint8_t> refused_once_;
  std::vector<Accumulator> vehicle_acc_;
  Accumulator acc_all_, acc_network_, acc_degraded_, acc_cv_;
  uint64_t mirror_mismatches_ = 0;
  int64_t estimate_ns_ = 0;
  Work expected_work_;
  uint32_t rotate_ = 0;
};

void CheckOptions(const Feed& feed, const SimOptions& options) {
  if (options.max_vehicles == 0) throw std::invalid_argument("max_vehicles must be at least 1");
  if (options.every == 0) throw std::invalid_argument("every must be at least 1");
  if (!(options.fps > 0) || !std::isfinite(options.fps)) throw std::invalid_argument("fps must be positive");
  if (!std::isfinite(options.deadline_us)) throw std::invalid_argument("the deadline must be finite");
  if (feed.frames.empty()) throw std::invalid_argument("the feed has no frames");
}

}  // namespace

SimResult Simulate(const uint8_t* model, size_t model_size, const Feed& feed, const SimOptions& options) {
  CheckOptions(feed, options);
  SimResult r;
  r.max_vehicles = options.max_vehicles;
  r.every = options.every;
  r.evict_after = options.evict_after;
  r.fps = options.fps;
  r.deadline_us = options.deadline_us > 0 ? options.deadline_us : 1e6 / options.fps;
  r.realtime = options.realtime;
  r.degraded_mode = options.degraded_mode;
  r.batch = options.batch;
  r.injected = feed.injected;
  r.allocation_counter_method = AllocationCounterMethod();
  r.allocation_counter_verified = AllocationCounterSelfTest();

  // ---- everything the replay needs, before Init: the runtime's own description of the model ----
  ModelInfo described;
  Status st = Forecaster::Verify(model, model_size, options.max_vehicles, &described);
  if (st != Status::kOk) throw RuntimeError(std::string("the runtime rejects the model: ") + StatusName(st), st);
  const size_t required = described.arena_bytes;
  r.arena_required_bytes = required;
  r.arena_bytes = options.arena_bytes ? options.arena_bytes : required;
  Arena arena(static_cast<size_t>(r.arena_bytes));
  Replay replay(feed, options, described.alpha, described.horizon, &r);
  if (described.input_channels == 4) {  // a box-input model on positions alone would forecast from zeros
    bool boxes = false;
    for (const FeedObservation& o : feed.observations) boxes = boxes || o.w > 0 || o.h > 0;
    if (!boxes) {
      throw RuntimeError("the model takes box sizes as inputs, but the tracks carry none (w = h = 0)",
                         Status::kBoxRequired);
    }
  }

  // ---- Init, once; from here on nothing may allocate ----
  Forecaster fc;
  st = fc.Init(model, model_size, arena.data, static_cast<size_t>(r.arena_bytes), options.max_vehicles);
  if (st == Status::kArenaTooSmall) {
    throw RuntimeError("an arena of " + std::to_string(r.arena_bytes) + " bytes is too small: the model needs " +
                           std::to_string(required) + " bytes for " + std::to_string(options.max_vehicles) +
                           " vehicles (runtime status: " + StatusName(st) + ")",
                       st);
  }
  if (st != Status::kOk) throw RuntimeError(std::string("the runtime rejects the model: ") + StatusName(st), st);
  const AllocationCounts alloc_before = CurrentAllocations();
  r.model = fc.info();
  r.arena_used_bytes = fc.arena_used_bytes();
  r.kernel_path = fc.kernel_path_name();
  const Status warmup_status = replay.WarmUp(fc);
  if (warmup_status == Status::kOk) replay.Run(fc);
  r.heap_allocations_after_init = AllocationsBetween(alloc_before, CurrentAllocations());
  if (warmup_status != Status::kOk) {
    throw RuntimeError(std::string("the warm-up forecast failed: ") + StatusName(warmup_status), warmup_status);
  }
  replay.Summarise();
  return r;
}

}  // namespace trajcast::firmware_sim
