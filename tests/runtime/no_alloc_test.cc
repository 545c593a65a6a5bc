// The runtime never touches the heap: proven with a counting allocator and a positive control.
#include <doctest/doctest.h>

#include <cstdlib>
#include <memory>
#include <string>

#include "host/alloc_counter.h"
#include "tests/support/model_fixtures.h"
#include "toolchain/export/fold.h"
#include "trajcast/forecaster.h"
#include "trajcast/trajcast.h"

using trajcast::Forecaster;
using trajcast::Status;
using AllocationCounter = trajcast::host::ScopedAllocationCount;

TEST_SUITE("runtime.no_alloc") {
  TEST_CASE("positive control: the counter sees operator new, new[], malloc, aligned_alloc and posix_memalign") {
    REQUIRE(trajcast::host::AllocationCounterSelfTest());
    AllocationCounter counter;
    auto p = std::make_unique<std::string>(100, 'x');
    CHECK(counter.count() >= 1u);
    uint64_t before = counter.count();
    int* volatile arr = new int[16];
    CHECK(counter.count() == before + 1);
    delete[] arr;
    before = counter.count();
    void* volatile m = std::malloc(64);
    CHECK(counter.count() == before + 1);
    std::free(m);
    before = counter.count();
    void* volatile a = std::aligned_alloc(64, 128);
    CHECK(counter.count() == before + 1);
    std::free(a);
    before = counter.count();
    void* pm = nullptr;
    CHECK(posix_memalign(&pm, 64, 128) == 0);
    CHECK(counter.count() == before + 1);
    std::free(pm);
  }

  TEST_CASE("Init and thousands of Observe and Forecast calls allocate nothing, layer and folded forms") {
    for (int folded = 0; folded < 2; ++folded)
    for (trajcast::Strategy s : {trajcast::Strategy::kJoint, trajcast::Strategy::kIndependent,
                                 trajcast::Strategy::kIterative}) {
      trajcast::testing::SmallModelOptions o;
      o.strategy = s;
      if (folded) o.activation = trajcast::formats::Activation::kLinear;
      const trajcast::formats::ModelSpec spec = folded ? trajcast::exporter::FoldModel(trajcast::testing::SmallModel(o))
                                                       : trajcast::testing::SmallModel(o);
      const trajcast::testing::AlignedBytes model(trajcast::formats::BuildModelFile(spec));
      size_t need = 0;
      REQUIRE(Forecaster::RequiredArenaBytes(model.data(), model.size, 8, &need) == Status::kOk);
      trajcast::testing::Arena arena(need);
      Forecaster f;
      std::vector<float> out(8 * 12);
      trajcast::ForecastEntry entries[8];

      AllocationCounter counter;
      REQUIRE(f.Init(model.data(), model.size, arena.data(), need, 8) == Status::kOk);
      size_t forecasts = 0;
      for (uint32_t frame = 0; frame < 1000; ++frame) {
        for (uint32_t v = 0; v < 10; ++v) {  // 10 ids for 8 slots: capacity refusals too
          if ((frame + v) % 97 == 0) f.Remove(v);
          f.Observe(v, frame, float(frame + v), float(frame) * 0.5f);
        }
        if (frame % 4 == 0) {
          size_t n = 0;
          f.ForecastAll(entries, 8, out.data(), out.size(), &n);
          forecasts += n;
        } else if (frame % 4 == 2) {
          const uint32_t due[3] = {frame % 10, (frame + 3) % 10, (frame + 6) % 10};
          f.ForecastSelected(due, 3, entries, 8, out.data(), out.size());
          for (uint32_t i = 0; i < 3; ++i) forecasts += entries[i].status == Status::kOk;
        } else {
          forecasts += f.Forecast(frame % 10, out.data(), 12) == Status::kOk;
        }
        uint32_t evicted = 0;
        f.EvictStale(frame, 3, &evicted);
      }
      tc_forecaster cfc{};
      CHECK(tc_init(&cfc, model.data(), model.size, arena.data(), need, 8) == TC_OK);
      CHECK(counter.count() == 0u);
      CHECK(forecasts > 1000u);
    }
  }
}
