// The runtime's per-frame API driven by fuzzer input. Byte 0 picks one of the seed models, byte 1
// the capacity; the rest decodes into at most kMaxOps calls of Observe / Forecast / ForecastAll /
// ForecastNextReady / Remove / EvictStale / IsReady / re-Init, with ids from a small set (so they
// collide) or raw, frames stepping forward, backward, with gaps or raw, and positions that are
// plausible or raw float bits (NaN, inf, huge, denormal).
//
// A shadow of the vehicle table written from forecaster.h's rules predicts every status exactly,
// and every forecast is compared bit for bit with a fresh forecaster fed the shadow's window;
// statuses are valid enum values, outputs are finite when kOk, vehicle_count <= max_vehicles,
// and no call writes outside its exact heap buffer.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <map>
#include <vector>

#include "fuzz/fuzz_support.h"

namespace {

using trajcast::ForecastEntry;
using trajcast::Forecaster;
using trajcast::Status;
using trajcast::fuzz::ByteReader;
using trajcast::fuzz::ExactBuffer;

constexpr size_t kMaxOps = 512;

struct Model {
  std::vector<uint8_t> bytes;  // copied into an aligned buffer per run
};

const std::vector<Model>& Models() {
  static const std::vector<Model> models = [] {
    std::vector<Model> m;
    for (const auto& spec : trajcast::fuzz::SeedModelSpecs()) m.push_back({trajcast::formats::BuildModelFile(spec)});
    return m;
  }();
  return models;
}

struct ShadowVehicle {
  uint32_t last_frame = 0;
  std::vector<float> window;  // the last <= alpha positions, oldest first, consecutive frames
};

class Harness {
 public:
  Harness(const uint8_t* model, size_t size, uint32_t max_vehicles)
      : model_(model), size_(size), max_vehicles_(max_vehicles) {
    size_t needed = 0;
    FUZZ_CHECK(Forecaster::RequiredArenaBytes(model, size, max_vehicles, &needed) == Status::kOk);
    arena_ = std::make_unique<ExactBuffer>(needed, trajcast::kArenaAlignment);
    Reinit();
    size_t one = 0;
    FUZZ_CHECK(Forecaster::RequiredArenaBytes(model, size, 1, &one) == Status::kOk);
    ref_arena_ = std::make_unique<ExactBuffer>(one, trajcast::kArenaAlignment);
  }

  void Reinit() {
    FUZZ_CHECK(f_.Init(model_, size_, arena_->data(), arena_->size(), max_vehicles_) == Status::kOk);
    shadow_.clear();
    alpha_ = f_.info().alpha;
    ch_ = f_.info().input_channels;
    floats_ = 2 * static_cast<size_t>(f_.info().horizon);
    work_set_ = false;
  }

  // with_box: ObserveBox(x, y, w, h), else Observe(x, y) (kBoxRequired on a box model). The
  // shadow keeps what the model reads: (x, y), or (x, y, w, h) with box inputs.
  void Observe(uint32_t id, uint32_t frame, float x, float y, bool with_box = false, float w = 0, float h = 0) {
    Status expect = Status::kOk;
    auto it = shadow_.find(id);
    const bool bad_box = with_box && !(w >= 0.0f && h >= 0.0f && std::isfinite(w) && std::isfinite(h));
    if (!with_box && ch_ == 4) {
      expect = Status::kBoxRequired;
    } else if (!std::isfinite(x) || !std::isfinite(y) || bad_box) {
      expect = Status::kNonFiniteInput;
    } else if (it == shadow_.end()) {
      if (shadow_.size() == max_vehicles_) expect = Status::kCapacityFull;
    } else if (frame <= it->second.last_frame) {
      expect = Status::kOutOfOrderFrame;
    }
    const Status got = with_box ? f_.ObserveBox(id, frame, x, y, w, h) : f_.Observe(id, frame, x, y);
    FUZZ_CHECK(trajcast::fuzz::IsValidStatus(got));
    FUZZ_CHECK(got == expect);
    if (got != Status::kOk) return;
    ShadowVehicle& v = shadow_[id];
    if (it != shadow_.end() && frame != v.last_frame + 1) v.window.clear();
    v.window.push_back(x);
    v.window.push_back(y);
    if (ch_ == 4) v.window.push_back(w), v.window.push_back(h);
    if (v.window.size() > ch_ * alpha_) v.window.erase(v.window.begin(), v.window.begin() + ch_);
    v.last_frame = frame;
  }

  bool ShadowReady(uint32_t id) const {
    auto it = shadow_.find(id);
    return it != shadow_.end() && it->second.window.size() == ch_ * alpha_;
  }

  // What a fresh forecaster says for this window: the reference for every forecast.
  Status Reference(const std::vector<float>& window, std::vector<float>* out) {
    Forecaster r;
    FUZZ_CHECK(r.Init(model_, size_, ref_arena_->data(), ref_arena_->size(), 1) == Status::kOk);
    for (uint32_t t = 0; t < alpha_; ++t) {
      const float* s = &window[ch_ * t];
      FUZZ_CHECK((ch_ == 4 ? r.ObserveBox(1, t, s[0], s[1], s[2], s[3]) : r.Observe(1, t, s[0], s[1])) == Status::kOk);
    }
    out->assign(floats_, 0.0f);
    return r.Forecast(1, out->data(), floats_);
  }

  void CheckOutput(Status got, const float* out, uint32_t id) {
    FUZZ_CHECK(got == Status::kOk || got == Status::kNonFiniteOutput);
    if (got == Status::kOk) {
      for (size_t i = 0; i < floats_; ++i) FUZZ_CHECK(std::isfinite(out[i]));
    }
    std::vector<float> expect;
    FUZZ_CHECK(Reference(shadow_.at(id).window, &expect) == got);
    FUZZ_CHECK(std::memcmp(expect.data(), out, floats_ * sizeof(float)) == 0);
  }

  void CheckWork() {
    const uint64_t w = f_.last_work().multiply_adds;
    if (!work_set_) {
      per_forecast_work_ = w;
      work_set_ = true;
    }
    FUZZ_CHECK(w == per_forecast_work_);
  }

  void Forecast(uint32_t id, bool short_buffer) {
    const size_t n = short_buffer ? floats_ - 1 : floats_;
    ExactBuffer buf(n * sizeof(float) + 1, alignof(float));
    float* out = reinterpret_cast<float*>(buf.data());
    const Status got = f_.Forecast(id, out, n);
    FUZZ_CHECK(trajcast::fuzz::IsValidStatus(got));
    if (short_buffer) {
      FUZZ_CHECK(got == Status::kOutputTooSmall);
      return;
    }
    if (shadow_.count(id) == 0) {
      FUZZ_CHECK(got == Status::kUnknownVehicle);
    } else if (!ShadowReady(id)) {
      FUZZ_CHECK(got == Status::kTooFewObservations);
    } else {
      CheckOutput(got, out, id);
      CheckWork();
    }
  }

  void ForecastAll(size_t max_entries, bool short_out) {
    size_t ready = 0;
    for (const auto& [id, v] : shadow_) ready += ShadowReady(id) ? 1 : 0;
    const size_t out_n = short_out && ready > 0 ? ready * floats_ - 1 : ready * floats_;
    ExactBuffer entries_buf(max_entries * sizeof(ForecastEntry) + 1, alignof(ForecastEntry));
    ExactBuffer out_buf(out_n * sizeof(float) + 1, alignof(float));
    auto* entries = reinterpret_cast<ForecastEntry*>(entries_buf.data());
    auto* out = reinterpret_cast<float*>(out_buf.data());
    size_t count = 99;
    const Status got = f_.ForecastAll(entries, max_entries, out, out_n, &count);
    FUZZ_CHECK(trajcast::fuzz::IsValidStatus(got));
    if (ready > max_entries || out_n < ready * floats_) {
      FUZZ_CHECK(got == Status::kOutputTooSmall);
      FUZZ_CHECK(count == 0);
      return;
    }
    FUZZ_CHECK(got == Status::kOk);
    FUZZ_CHECK(count == ready);
    std::map<uint32_t, int> seen;
    for (size_t i = 0; i < count; ++i) {
      const ForecastEntry& e = entries[i];
      FUZZ_CHECK(ShadowReady(e.vehicle_id));
      FUZZ_CHECK(++seen[e.vehicle_id] == 1);
      FUZZ_CHECK(e.output_offset == i * floats_);
      CheckOutput(e.status, out + e.output_offset, e.vehicle_id);
    }
    if (count > 0) {
      FUZZ_CHECK(f_.last_work().multiply_adds == per_forecast_work_ * count || !work_set_);
    }
  }

  void ForecastNextReady() {
    uint32_t cursor = 0;
    size_t visited = 0, ready = 0;
    for (const auto& [id, v] : shadow_) ready += ShadowReady(id) ? 1 : 0;
    std::vector<float> out(floats_);
    for (;;) {
      uint32_t id = 0;
      Status fs = Status::kOk;
      const Status got = f_.ForecastNextReady(&cursor, &id, out.data(), floats_, &fs);
      FUZZ_CHECK(trajcast::fuzz::IsValidStatus(got));
      if (got == Status::kUnknownVehicle) break;
      FUZZ_CHECK(got == Status::kOk);
      FUZZ_CHECK(ShadowReady(id));
      CheckOutput(fs, out.data(), id);
      FUZZ_CHECK(++visited <= max_vehicles_);
    }
    FUZZ_CHECK(visited == ready);
    FUZZ_CHECK(cursor == max_vehicles_);
  }

  void Remove(uint32_t id) {
    const Status got = f_.Remove(id);
    FUZZ_CHECK(got == (shadow_.erase(id) == 1 ? Status::kOk : Status::kUnknownVehicle));
  }

  void EvictStale(uint32_t frame, uint32_t max_age) {
    uint32_t expect = 0;
    for (auto it = shadow_.begin(); it != shadow_.end();) {
      if (frame > it->second.last_frame && frame - it->second.last_frame > max_age) {
        it = shadow_.erase(it);
        ++expect;
      } else {
        ++it;
      }
    }
    uint32_t evicted = 12345;
    FUZZ_CHECK(f_.EvictStale(frame, max_age, &evicted) == Status::kOk);
    FUZZ_CHECK(evicted == expect);
  }

  void CheckCounts() {
    FUZZ_CHECK(f_.vehicle_count() <= max_vehicles_);
    FUZZ_CHECK(f_.vehicle_count() == shadow_.size());
    size_t ready = 0;
    for (const auto& [id, v] : shadow_) {
      ready += ShadowReady(id) ? 1 : 0;
      FUZZ_CHECK(f_.IsReady(id) == ShadowReady(id));
    }
    FUZZ_CHECK(f_.ready_count() == ready);
  }

  uint32_t LastFrameOr(uint32_t id, uint32_t fallback) const {
    auto it = shadow_.find(id);
    return it == shadow_.end() ? fallback : it->second.last_frame;
  }
  bool Knows(uint32_t id) const { return shadow_.count(id) != 0; }
  bool BoxModel() const { return ch_ == 4; }

 private:
  const uint8_t* model_;
  size_t size_;
  uint32_t max_vehicles_;
  std::unique_ptr<ExactBuffer> arena_, ref_arena_;
  Forecaster f_;
  std::map<uint32_t, ShadowVehicle> shadow_;
  uint32_t alpha_ = 0;
  uint32_t ch_ = 2;  // input channels per observation (4 with box inputs)
  size_t floats_ = 0;
  bool work_set_ = false;
  uint64_t per_forecast_work_ = 0;
};

uint32_t PickId(ByteReader& in) {
  const uint8_t b = in.U8();
  if (b < 224) return b % 12;  // a dozen ids: collisions, refills, capacity
  if (b < 240) return 0xFFFFFFFFu - (b % 4);
  return in.U32();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  ByteReader in(data, size);
  const auto& models = Models();
  const Model& m = models[in.U8() % models.size()];
  const uint32_t max_vehicles = 1 + in.U8() % 8;
  ExactBuffer model(m.bytes.data(), m.bytes.size(), trajcast::kModelAlignment);
  Harness h(model.data(), model.size(), max_vehicles);
  uint32_t clock = 0;  // a shared frame counter most observations follow
  for (size_t op = 0; op < kMaxOps && !in.empty(); ++op) {
    const uint8_t code = in.U8();
    switch (code % 10) {
      case 0: case 1: case 2: case 3: {  // observations dominate, as in a real stream
        const uint32_t id = PickId(in);
        const uint8_t how = in.U8();
        uint32_t frame;
        if (how < 160) {
          frame = h.LastFrameOr(id, clock) + (h.Knows(id) ? 1 : 0);
        } else if (how < 200) {
          frame = h.LastFrameOr(id, clock) + (how % 5);  // repeats and small gaps
        } else if (how < 230) {
          frame = h.LastFrameOr(id, clock) - (how % 3);  // backwards
        } else {
          frame = in.U32();
        }
        if (frame > clock) clock = frame;
        const float x = in.Coordinate(), y = in.Coordinate();
        if (how % 4 == 3) {  // with a box (box models need it; (x, y) models check and drop it)
          const float w = in.Coordinate(), bh = in.Coordinate();
          h.Observe(id, frame, x, y, true, w, bh);
        } else {
          h.Observe(id, frame, x, y, h.BoxModel() && how % 8 != 1, 40.0f, 30.0f);
        }
        break;
      }
      case 4: h.Forecast(PickId(in), in.U8() == 0); break;
      case 5: h.ForecastAll(in.U8() % 10, in.U8() < 16); break;
      case 6: h.ForecastNextReady(); break;
      case 7: h.Remove(PickId(in)); break;
      case 8: {
        const uint8_t how = in.U8();
        const uint32_t frame = how < 200 ? clock + how % 8 : in.U32();
        const uint32_t age = how % 2 ? in.U8() % 6 : in.U32();
        h.EvictStale(frame, age);
        break;
      }
      case 9:
        if (code == 9) h.Reinit();  // rarely: re-initialising empties the table
        break;
    }
    h.CheckCounts();
  }
  return 0;
}
