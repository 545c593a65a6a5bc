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

void PrintUint(size_t v) {
  char buf[24];
  int k = 23;
  buf[k] = '\0';
  do {
    buf[--k] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v && k > 0);
  trajcast::semihost::Write(buf + k);
}
}  // namespace

int main() {
  trajcast::semihost::Write("trajcast runtime on Cortex-M7 (qemu mps2-an500), golden forecasts:\n");
  const auto r = trajcast::golden::RunGolden(g_arena, sizeof g_arena, &Print);
  PrintUint(r.bit_identical_to_x86_64);
  trajcast::semihost::Write(" of ");
  PrintUint(r.cases - 1);
  trajcast::semihost::Write(" forecasts bit-identical to x86-64\n");
  PrintUint(r.cases - r.failures);
  trajcast::semihost::Write(" passed, ");
  PrintUint(r.failures);
  trajcast::semihost::Write(" failed\n");
  return r.failures == 0 && r.cases > 0 ? 0 : 1;
}
