// What both model-loader targets do with one candidate model file: the runtime's whole loading
// contract, then forecasts, then a round trip through the host reader and writer.
//
// Invariants (each a FUZZ_CHECK):
//  - every status is a valid enum value; the same bytes at an odd address give kModelMisaligned;
//  - RequiredArenaBytes, PlanScratchBytes and Init agree: Init with that many bytes succeeds,
//    with one granule less reports kArenaTooSmall, and arena_used_bytes() equals it;
//  - a rejected model leaves the forecaster uninitialised, with the same status from Init;
//  - forecasts of an accepted model return kOk (all outputs finite) or kNonFiniteOutput, write
//    nothing outside [horizon][2] (exact heap buffers), and report the same work every call;
//  - formats::ParseModelFile reads every file the runtime accepts, and BuildModelFile of what it
//    read gives a file that forecasts bit-identically.
#ifndef TRAJCAST_FUZZ_EXERCISE_MODEL_H_
#define TRAJCAST_FUZZ_EXERCISE_MODEL_H_

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "fuzz/fuzz_support.h"
#include "trajcast/planning.h"

namespace trajcast::fuzz {

// Arena cap: larger (legal) models are checked up to Init's size computation only.
inline constexpr size_t kMaxFuzzArenaBytes = size_t{64} << 20;

struct ForecastRecord {
  Status status = Status::kOk;
  std::vector<float> out;
  uint64_t multiply_adds = 0;
};

// Loads the model (already accepted by RequiredArenaBytes) and forecasts two vehicles with fixed
// pasts; returns one record per vehicle.
inline std::vector<ForecastRecord> ForecastFixedPasts(const uint8_t* model, size_t size, size_t needed) {
  ExactBuffer arena(needed, kArenaAlignment);
  Forecaster f;
  FUZZ_CHECK(f.Init(model, size, arena.data(), needed, 2) == Status::kOk);
  FUZZ_CHECK(f.initialized());
  FUZZ_CHECK(f.arena_used_bytes() == needed);
  const ModelInfo& info = f.info();
  FUZZ_CHECK(info.alpha >= 1 && info.alpha <= kMaxAlpha);
  FUZZ_CHECK(info.beta > info.alpha && info.horizon == info.beta - info.alpha && info.horizon <= kMaxHorizon);
  FUZZ_CHECK(info.num_networks >= 1 && info.num_networks <= kMaxNetworks);
  FUZZ_CHECK(info.input_channels == 2 || info.input_channels == 4);
  const bool box = info.input_channels == 4;  // a box-input model: observed with the box size
  if (box) FUZZ_CHECK(f.Observe(7, 0, 1.0f, 1.0f) == Status::kBoxRequired);
  auto observe = [&](uint32_t id, uint32_t frame, float x, float y, float w) {
    return box ? f.ObserveBox(id, frame, x, y, w, 0.75f * w) : f.Observe(id, frame, x, y);
  };
  for (uint32_t t = 0; t < info.alpha; ++t) {
    const float ft = static_cast<float>(t);
    FUZZ_CHECK(observe(7, t, 100.0f + 3.0f * ft, 50.0f - 1.5f * ft, 40.0f + ft) == Status::kOk);
    // Box sizes stay positive for any alpha (up to kMaxAlpha): a negative one is refused.
    FUZZ_CHECK(observe(9, 1000 + t, -20.0f + 0.5f * ft * ft, 300.0f, 80.0f + 0.25f * ft) == Status::kOk);
  }
  FUZZ_CHECK(f.ready_count() == 2);
  const size_t floats = 2 * static_cast<size_t>(info.horizon);
  std::vector<ForecastRecord> records;
  for (uint32_t id : {7u, 9u}) {
    ExactBuffer out(floats * sizeof(float), alignof(float));
    float* o = reinterpret_cast<float*>(out.data());
    ForecastRecord r;
    r.status = f.Forecast(id, o, floats);
    FUZZ_CHECK(r.status == Status::kOk || r.status == Status::kNonFiniteOutput);
    r.out.assign(o, o + floats);
    if (r.status == Status::kOk) {
      for (float v : r.out) FUZZ_CHECK(std::isfinite(v));
    }
    r.multiply_adds = f.last_work().multiply_adds;
    if (!records.empty()) FUZZ_CHECK(r.multiply_adds == records.front().multiply_adds);
    records.push_back(std::move(r));
  }
  float one[1];  // claims floats - 1: rejected before anything is written
  FUZZ_CHECK(f.Forecast(7, one, floats - 1) == Status::kOutputTooSmall);
  return records;
}

inline bool SameRecords(const std::vector<ForecastRecord>& a, const std::vector<ForecastRecord>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].status != b[i].status || a[i].multiply_adds != b[i].multiply_adds) return false;
    if (a[i].out.size() != b[i].out.size()) return false;
    // Bitwise: NaN payloads from identical arithmetic are identical too.
    if (std::memcmp(a[i].out.data(), b[i].out.data(), a[i].out.size() * sizeof(float)) != 0) return false;
  }
  return true;
}

inline void ExerciseModel(const uint8_t* data, size_t size) {
  ExactBuffer model(data, size, kModelAlignment);
  size_t needed = 0;
  const Status st = Forecaster::RequiredArenaBytes(model.data(), size, 2, &needed);
  FUZZ_CHECK(IsValidStatus(st));
  uint64_t scratch = 0;
  const Status plan_st = planning::PlanScratchBytes(model.data(), size, &scratch);
  FUZZ_CHECK(IsValidStatus(plan_st));
  if (st == Status::kOk) FUZZ_CHECK(plan_st == Status::kOk);
  if (plan_st != Status::kOk) FUZZ_CHECK(st == plan_st);

  if (size > 0) {  // the same bytes one byte off alignment
    ExactBuffer shifted(size + 1, kModelAlignment);
    std::memcpy(shifted.data() + 1, data, size);
    size_t ignored = 0;
    FUZZ_CHECK(Forecaster::RequiredArenaBytes(shifted.data() + 1, size, 2, &ignored) == Status::kModelMisaligned);
  }

  // ParseModelFile is the host reader: any bytes, only std::runtime_error on bad input.
  std::vector<uint8_t> as_vector(data, data + size);
  bool host_read = false;
  formats::ModelSpec spec;
  try {
    spec = formats::ParseModelFile(as_vector);
    host_read = true;
  } catch (const std::runtime_error&) {
  }

  if (st != Status::kOk) {
    ExactBuffer arena(4096, kArenaAlignment);
    Forecaster f;
    FUZZ_CHECK(f.Init(model.data(), size, arena.data(), arena.size(), 2) == st);
    FUZZ_CHECK(!f.initialized());
    return;
  }
  FUZZ_CHECK(needed % kArenaAlignment == 0);
  if (needed > kMaxFuzzArenaBytes) return;
  {
    ExactBuffer small(needed - kArenaAlignment, kArenaAlignment);
    Forecaster f;
    FUZZ_CHECK(f.Init(model.data(), size, small.data(), small.size(), 2) == Status::kArenaTooSmall);
    FUZZ_CHECK(!f.initialized());
  }
  const std::vector<ForecastRecord> first = ForecastFixedPasts(model.data(), size, needed);

  FUZZ_CHECK(host_read);  // the host reader reads everything the runtime accepts
  std::vector<uint8_t> rebuilt;
  try {
    rebuilt = formats::BuildModelFile(spec);
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "BuildModelFile rejects what the runtime accepted: %s\n", e.what());
    FUZZ_CHECK(false);
  }
  ExactBuffer again(rebuilt.data(), rebuilt.size(), kModelAlignment);
  size_t needed_again = 0;
  FUZZ_CHECK(Forecaster::RequiredArenaBytes(again.data(), again.size(), 2, &needed_again) == Status::kOk);
  FUZZ_CHECK(needed_again == needed);
  FUZZ_CHECK(SameRecords(first, ForecastFixedPasts(again.data(), again.size(), needed_again)));
}

}  // namespace trajcast::fuzz

#endif  // TRAJCAST_FUZZ_EXERCISE_MODEL_H_
