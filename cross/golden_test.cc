// The golden forecasts (cross/golden.h) as a doctest case, for hosted CPUs (x86-64, aarch64).
#include <doctest/doctest.h>

#include <cstdio>
#include <vector>

#include "cross/golden.h"

TEST_SUITE("cross.golden") {
  TEST_CASE("fixed models on fixed pasts match the float64 reference within 1e-5 relative") {
    std::vector<uint64_t> storage(4 << 17);  // 4 MB, 16-byte aligned through uint64_t + offset
    auto* arena = reinterpret_cast<uint8_t*>((reinterpret_cast<uintptr_t>(storage.data()) + 15) / 16 * 16);
    const auto r = trajcast::golden::RunGolden(arena, storage.size() * 8 - 16, [](const char* line) {
      std::printf("  %s\n", line);
    });
    std::printf("  %zu of %zu forecasts bit-identical to x86-64\n", r.bit_identical_to_x86_64, r.cases - 1);
    CHECK(r.cases == trajcast::golden::kNumCases + 1);
    CHECK(r.failures == 0);
  }
}
