// The bare-metal test: golden forecasts (cross/golden.h) and C API statuses on the Cortex-M7,
// in a static arena; prints one line per case and "N passed, M failed"; exit code 0 on success.
#include <cstddef>
#include <cstdint>

#include "cross/cortex-m7/semihost.h"
#include "cross/golden.h"

namespace {
alignas(16) uint8_t g_arena[512 * 1024];

void Print(const char* line) {
  trajcast::semihost::Write("  ");
  trajcast::semihost::Write(line);
  trajcast::semihost::Write("\n");
}

}  // namespace

int main() {
  trajcast::semihost::Write("trajcast runtime on Cortex-M7 (qemu mps2-an500), golden forecasts:\n");
  const auto r = trajcast::golden::RunGolden(g_arena, sizeof g_arena, &Print);
  trajcast::semihost::WriteUint(r.bit_identical_to_x86_64);
  trajcast::semihost::Write(" of ");
  trajcast::semihost::WriteUint(r.cases - 1);
  trajcast::semihost::Write(" forecasts bit-identical to x86-64\n");
  trajcast::semihost::WriteUint(r.cases - r.failures);
  trajcast::semihost::Write(" passed, ");
  trajcast::semihost::WriteUint(r.failures);
  trajcast::semihost::Write(" failed\n");
  return r.failures == 0 && r.cases > 0 ? 0 : 1;
}
