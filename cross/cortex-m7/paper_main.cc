// The paper's CNN on the Cortex-M7 (qemu mps2-an500, bare metal): the folded fp16 model file
// (cross/paper_m7.h, in flash) verified by Init, one vehicle observed, one forecast checked
// against the build host's forecast (relative tolerance kRelTol) and compared with the float64
// reference of the unfolded network. Three forecasts run between calls of trajcast_m7_mark, a
// marker the instruction-counting qemu plugin (cross/qemu_insn_count.c) reports, so the
// instructions one forecast executes can be read off. Exit code 0 when the forecast matches.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "cross/cortex-m7/semihost.h"
#include "cross/paper_m7.h"
#include "trajcast/forecaster.h"

extern "C" __attribute__((noinline, used)) void trajcast_m7_mark(uint32_t tag) {
  asm volatile("" : : "r"(tag) : "memory");  // the plugin only needs this function's entry
}

namespace {

namespace pm = trajcast::paper_m7;
using trajcast::Status;

alignas(16) uint8_t g_arena[256 * 1024];


void WriteNano(double v) {  // v as an integer count of billionths
  trajcast::semihost::WriteUint(static_cast<uint64_t>(std::llround(v * 1e9)));
  trajcast::semihost::Write("e-9");
}

void Line(const char* a, uint64_t v, const char* b) {
  trajcast::semihost::Write(a);
  trajcast::semihost::WriteUint(v);
  trajcast::semihost::Write(b);
}

}  // namespace

int main() {
  using trajcast::semihost::Write;
  const size_t size = static_cast<size_t>(trajcast_paper_model_end - trajcast_paper_model);
  Write("paper CNN, folded fp16, in flash (qemu mps2-an500):\n");
  Line("  model file ", size, " bytes\n");
  size_t need = 0;
  Status st = trajcast::Forecaster::RequiredArenaBytes(trajcast_paper_model, size, 1, &need);
  if (st != Status::kOk || need > sizeof g_arena) {
    Write("  FAIL: RequiredArenaBytes: ");
    Write(trajcast::StatusName(st));
    Write("\n");
    return 1;
  }
  Line("  arena ", need, " bytes for 1 vehicle\n");
  static trajcast::Forecaster f;
  st = f.Init(trajcast_paper_model, size, g_arena, need, 1);
  for (uint32_t t = 0; t < pm::kAlpha && st == Status::kOk; ++t) st = f.Observe(1, t, pm::kPast[2 * t], pm::kPast[2 * t + 1]);
  float out[2 * pm::kHorizon];
  trajcast_m7_mark(0);
  for (uint32_t rep = 1; rep <= 3 && st == Status::kOk; ++rep) {
    st = f.Forecast(1, out, 2 * pm::kHorizon);
    trajcast_m7_mark(rep);
  }
  if (st != Status::kOk) {
    Write("  FAIL: ");
    Write(trajcast::StatusName(st));
    Write("\n");
    return 1;
  }
  Write("  kernel path ");
  Write(f.kernel_path_name());
  Line(", multiply-adds per forecast ", f.last_work().multiply_adds, " (x86-64: ");
  trajcast::semihost::WriteUint(pm::kX86MultiplyAdds);
  Write(")\n");
  double worst_host = 0, worst_ref = 0;
  size_t bad = 0;
  for (size_t i = 0; i < 2 * pm::kHorizon; ++i) {
    const double host = pm::kX86Out[i];
    const double rel = std::fabs(double(out[i]) - host) / std::fmax(1.0, std::fabs(host));
    worst_host = std::fmax(worst_host, rel);
    worst_ref = std::fmax(worst_ref, std::fabs(double(out[i]) - pm::kReference[i]));
    if (!(rel <= pm::kRelTol)) ++bad;
  }
  Write("  worst relative difference to the x86-64 forecast (");
  Write(pm::kX86KernelPath);
  Write("): ");
  WriteNano(worst_host);
  Write(" (tolerance 100000e-9)\n  worst |forecast - float64 reference of the unfolded network|: ");
  WriteNano(worst_ref);
  Write(" px\n");
  const bool ok = bad == 0 && f.last_work().multiply_adds == pm::kX86MultiplyAdds;
  Write(ok ? "  passed\n" : "  FAILED\n");
  return ok ? 0 : 1;
}
