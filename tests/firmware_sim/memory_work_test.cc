// Zero heap allocations after Init (with the counter's positive control), the deterministic work
// counter, the arena rules and the runtime's answers to bad models.
#include <doctest/doctest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "host/alloc_counter.h"
#include "tests/firmware_sim/sim_fixtures.h"
#include "tests/support/model_fixtures.h"

namespace {

using namespace trajcast::firmware_sim;
using namespace trajcast::firmware_sim::testing;
using trajcast::host::AllocationCounterSelfTest;
using trajcast::host::CurrentAllocations;
using trajcast::Forecaster;
using trajcast::Status;
using trajcast::Work;

const std::vector<uint8_t>& Model() {
  static const std::vector<uint8_t> m = SmallModelBytes();
  return m;
}

void* volatile g_sink = nullptr;

uint64_t Count() { return CurrentAllocations().total(); }

// Forecasts one vehicle whose alpha observations come from `position` and returns the work.
Work WorkFor(const std::vector<uint8_t>& model, uint32_t alpha, uint32_t horizon,
             const std::function<std::pair<float, float>(uint32_t)>& position) {
  size_t need = 0;
  REQUIRE(Forecaster::RequiredArenaBytes(model.data(), model.size(), 1, &need) == Status::kOk);
  std::vector<uint8_t> storage(need + 64);
  uint8_t* arena = storage.data() + (64 - reinterpret_cast<uintptr_t>(storage.data()) % 64) % 64;
  auto fc = std::make_unique<Forecaster>();
  REQUIRE(fc->Init(model.data(), model.size(), arena, need, 1) == Status::kOk);
  for (uint32_t t = 0; t < alpha; ++t) {
    const auto [x, y] = position(t);
    REQUIRE(fc->Observe(3, t, x, y) == Status::kOk);
  }
  std::vector<float> out(2 * horizon);
  REQUIRE(fc->Forecast(3, out.data(), out.size()) == Status::kOk);
  return fc->last_work();
}

bool SameWork(const Work& a, const Work& b) {
  return a.multiply_adds == b.multiply_adds && a.kernel_calls == b.kernel_calls && a.network_calls == b.network_calls;
}

}  // namespace

TEST_SUITE("firmware_sim.alloc_counter") {
  TEST_CASE("the positive control: every kind of heap allocation is counted") {
    CHECK(AllocationCounterSelfTest());
    uint64_t before = Count();
    g_sink = new double(1.0);
    CHECK(Count() > before);
    delete static_cast<double*>(g_sink);

    before = Count();
    g_sink = new int[64];
    CHECK(Count() > before);
    delete[] static_cast<int*>(g_sink);

    before = Count();
    g_sink = std::malloc(100);
    CHECK(Count() > before);
    before = Count();
    g_sink = std::realloc(g_sink, 100000);
    CHECK(Count() > before);
    std::free(g_sink);

    before = Count();
    g_sink = std::calloc(10, 10);
    CHECK(Count() > before);
    std::free(g_sink);

    before = Count();
    void* p = nullptr;
    REQUIRE(posix_memalign(&p, 64, 256) == 0);
    g_sink = p;
    CHECK(Count() > before);
    std::free(g_sink);

    before = Count();
    g_sink = std::aligned_alloc(64, 256);
    CHECK(Count() > before);
    std::free(g_sink);

    before = Count();
    g_sink = new (std::align_val_t(128)) char[300];
    CHECK(Count() > before);
    operator delete[](g_sink, std::align_val_t(128));

    before = Count();
    {
      std::string s(1000, 'x');  // libstdc++ allocates inside the shared library
      g_sink = s.data();
    }
    CHECK(Count() > before);
  }

  TEST_CASE("arithmetic alone allocates nothing") {
    const uint64_t before = Count();
    volatile double acc = 0;
    for (int i = 0; i < 1000; ++i) acc = acc + std::sqrt(static_cast<double>(i));
    CHECK(Count() == before);
  }
}

TEST_SUITE("firmware_sim.memory") {
  TEST_CASE("the replay loop makes no heap allocation after Init, with faults and pacing") {
    FaultOptions f;
    f.drop = f.nan = f.duplicate = f.shuffle = f.id_switch = 0.05;
    f.burst = 10;
    const Feed feed = BuildFeed(Tracks({LinearTrack(1, 0, 59), LinearTrack(2, 3, 50, 500), LinearTrack(3, 10, 59, 800)}), f);
    SimOptions o;
    o.max_vehicles = 6;
    o.realtime = true;
    o.fps = 5000;
    o.deadline_us = 1e9;
    const SimResult r = Run(Model(), feed, o);
    CHECK(r.allocation_counter_verified);
    CHECK(r.heap_allocations_after_init == 0);
    CHECK(r.forecasts > 0);
  }

  TEST_CASE("the arena is exactly what the runtime asks for unless given, and a small one is refused") {
    const Feed feed = BuildFeed(Tracks({LinearTrack(1, 0, 29)}), FaultOptions());
    const SimResult exact = Run(Model(), feed, RuleOptions(4));
    size_t need = 0;
    REQUIRE(Forecaster::RequiredArenaBytes(Model().data(), Model().size(), 4, &need) == Status::kOk);
    CHECK(exact.arena_bytes == need);
    CHECK(exact.arena_used_bytes == need);

    SimOptions big = RuleOptions(4);
    big.arena_bytes = need + 4096;
    CHECK(Run(Model(), feed, big).arena_bytes == need + 4096);

    SimOptions small = RuleOptions(4);
    small.arena_bytes = need - 16;
    try {
      Run(Model(), feed, small);
      FAIL("a too-small arena was accepted");
    } catch (const RuntimeError& e) {
      CHECK(e.status() == Status::kArenaTooSmall);
      CHECK(std::string(e.what()).find("too small") != std::string::npos);
      CHECK(std::string(e.what()).find(std::to_string(need)) != std::string::npos);
    }
  }

  TEST_CASE("a model the runtime rejects is an error naming the runtime's status") {
    const Feed feed = BuildFeed(Tracks({LinearTrack(1, 0, 29)}), FaultOptions());
    std::vector<uint8_t> corrupt = Model();
    for (size_t i = 8; i < corrupt.size(); i += 7) corrupt[i] ^= 0x5A;
    std::vector<uint8_t> empty;
    std::vector<uint8_t> wrong_id = Model();
    std::memcpy(wrong_id.data() + 4, "XXXX", 4);
    for (const std::vector<uint8_t>* m : {&corrupt, &empty, &wrong_id}) {
      size_t need = 0;
      const Status expect = Forecaster::RequiredArenaBytes(m->data(), m->size(), 8, &need);
      REQUIRE(expect != Status::kOk);
      try {
        Simulate(m->data(), m->size(), feed, RuleOptions());
        FAIL("a bad model was accepted");
      } catch (const RuntimeError& e) {
        CHECK(e.status() == expect);
        CHECK(std::string(e.what()).find(trajcast::StatusName(expect)) != std::string::npos);
      }
    }
  }
}

TEST_SUITE("firmware_sim.work") {
  TEST_CASE("the work counter of a forecast is the same for any input values of one model") {
    const uint32_t alpha = kAlpha, horizon = kHorizon;
    const Work ref = WorkFor(Model(), alpha, horizon, [](uint32_t t) { return std::make_pair(100.0f + t, 50.0f); });
    CHECK(ref.multiply_adds > 0);
    CHECK(ref.kernel_calls > 0);
    CHECK(ref.network_calls == 1);
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> u(-1e6f, 1e6f);
    CHECK(SameWork(ref, WorkFor(Model(), alpha, horizon, [](uint32_t) { return std::make_pair(0.0f, 0.0f); })));
    CHECK(SameWork(ref, WorkFor(Model(), alpha, horizon, [](uint32_t) { return std::make_pair(-1e30f, 1e30f); })));
    CHECK(SameWork(ref, WorkFor(Model(), alpha, horizon, [](uint32_t) { return std::make_pair(1e-40f, -1e-40f); })));
    for (int i = 0; i < 10; ++i) {
      CHECK(SameWork(ref, WorkFor(Model(), alpha, horizon, [&](uint32_t) { return std::make_pair(u(rng), u(rng)); })));
    }
  }

  TEST_CASE("the paper's CNN does the same work for any input, and the replay reports it as constant") {
    const std::vector<uint8_t> paper = trajcast::formats::BuildModelFile(trajcast::testing::PaperJointModel());
    const Work ref = WorkFor(paper, 25, 25, [](uint32_t t) { return std::make_pair(600.0f + 3 * t, 200.0f); });
    CHECK(ref.multiply_adds > 50'000'000);  // about 52.7 M multiply-adds (NOTES.md)
    CHECK(SameWork(ref, WorkFor(paper, 25, 25, [](uint32_t) { return std::make_pair(0.0f, 0.0f); })));
    CHECK(SameWork(ref, WorkFor(paper, 25, 25, [](uint32_t t) { return std::make_pair(-5e5f * t, 7e7f); })));
  }

  TEST_CASE("two replays of different values report the same work per forecast") {
    const Feed a = BuildFeed(Tracks({LinearTrack(1, 0, 29)}), FaultOptions());
    const Feed b = BuildFeed(Tracks({LinearTrack(1, 0, 29, -4e5f, 9e5f, 1234.5f, -77.0f)}), FaultOptions());
    const SimResult ra = Run(Model(), a, RuleOptions());
    const SimResult rb = Run(Model(), b, RuleOptions());
    CHECK(ra.work_constant);
    CHECK(rb.work_constant);
    CHECK(SameWork(ra.work_per_forecast, rb.work_per_forecast));
    CHECK(SameWork(ra.work_per_forecast, WorkFor(Model(), kAlpha, kHorizon, [](uint32_t) {
                     return std::make_pair(1.0f, 2.0f);
                   })));
  }
}

TEST_SUITE("firmware_sim.timing") {
  TEST_CASE("realtime pacing never starts a frame before its slot") {
    const Feed feed = BuildFeed(Tracks({LinearTrack(1, 0, 19)}), FaultOptions());
    SimOptions o = RuleOptions();
    o.realtime = true;
    o.fps = 2000;
    const auto t0 = std::chrono::steady_clock::now();
    const SimResult r = Run(Model(), feed, o);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    CHECK(r.realtime);
    CHECK(seconds >= 19.0 / 2000);  // frame 19 starts no earlier than 19 periods in
  }

  TEST_CASE("latency figures are ordered and the histogram holds every frame") {
    const Feed feed = BuildFeed(Tracks({LinearTrack(1, 0, 59), LinearTrack(2, 0, 59, 400)}), FaultOptions());
    SimOptions o = RuleOptions();
    o.histogram_bins = 12;
    const SimResult r = Run(Model(), feed, o);
    CHECK(r.latency.min <= r.latency.median);
    CHECK(r.latency.median <= r.latency.p99);
    CHECK(r.latency.p99 <= r.latency.p999);
    CHECK(r.latency.p999 <= r.latency.max);
    CHECK(r.worst.latency_us == r.latency.max);
    CHECK(r.frame_latency_us.size() == 60);
    REQUIRE(r.histogram.counts.size() == 12);
    CHECK(r.histogram.edges_us.size() == 13);
    uint64_t total = 0;
    for (uint64_t c : r.histogram.counts) total += c;
    CHECK(total == 60);
    CHECK(r.histogram.edges_us.back() == doctest::Approx(r.latency.max));
  }
}
