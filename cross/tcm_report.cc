// Host tool: what a model file needs on a microcontroller, layer by layer as the runtime runs it
// today. Usage: trajcast_tcm_report [--paper] [FILE.tcm ...]   (--paper: the paper's CNN, built here)
//
// Per model: file bytes, weight bytes (fp32 as stored; fp16 and int8 as they would be), the arena
// for 1 and 8 vehicles (Forecaster::RequiredArenaBytes, exact), multiply-adds per forecast
// (the runtime's own work counter after one forecast), whether the file fits a 2 MB-flash part, and
// an ESTIMATE of Cortex-M7 cycles per forecast. The estimate is not a measurement (qemu does not
// model timing): the reference kernels accumulate each output in one float register, so every
// multiply-add waits on the previous add (VADD.F32 latency on the M7 is 3 cycles; the loads and the
// VMUL dual-issue beside it) -> about 3 cycles per multiply-add with weights in TCM, more when they
// stream from flash through the cache. The folded reduced-precision model (issue #9) changes these
// figures: run this tool on its .tcm.
#include <cstdio>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <vector>

#include "tests/support/model_fixtures.h"
#include "trajcast/forecaster.h"

namespace {

constexpr double kCyclesPerMacLow = 3.0;   // VADD latency bound, weights in TCM
constexpr double kCyclesPerMacHigh = 6.0;  // weights streamed from flash (wait states, cache misses)
constexpr double kClockHz = 600e6;         // a 600 MHz Cortex-M7 (i.MX RT1060 class)
constexpr size_t kFlashBytes = 2u << 20;

int Report(const char* name, const std::vector<uint8_t>& bytes) {
  const trajcast::formats::ModelSpec spec = trajcast::formats::ParseModelFile(bytes);
  size_t weights = 0, layers = 0;
  bool folded = false;
  for (const auto& n : spec.networks) {
    for (const auto& l : n.layers) {
      weights += l.weights.size() + l.weights_f16.size() + l.weights_i8.size() + l.weight_scales.size() + l.bias.size(), ++layers;
      folded = folded || l.kind == trajcast::formats::LayerKind::kFoldedConvPool;
    }
  }
  const char* form = folded ? "folded form" : "layer form";
  trajcast::testing::AlignedBytes model(bytes);
  size_t arena1 = 0, arena8 = 0;
  const trajcast::Status st = trajcast::Forecaster::RequiredArenaBytes(model.data(), model.size, 1, &arena1);
  if (st != trajcast::Status::kOk) {
    std::printf("%s: the runtime rejects it: %s\n", name, trajcast::StatusName(st));
    return 1;
  }
  trajcast::Forecaster::RequiredArenaBytes(model.data(), model.size, 8, &arena8);
  trajcast::testing::Arena arena(arena1);
  trajcast::Forecaster f;
  f.Init(model.data(), model.size, arena.data(), arena1, 1);
  for (uint32_t t = 0; t < spec.alpha; ++t) f.Observe(1, t, float(t), float(t));
  std::vector<float> out(2 * (spec.beta - spec.alpha));
  f.Forecast(1, out.data(), out.size());
  const double macs = double(f.last_work().multiply_adds);
  std::printf("%s\n", name);
  std::printf("  strategy %d, alpha %u, beta %u, %zu networks, %zu layers (%s)\n", int(spec.strategy), spec.alpha,
              spec.beta, spec.networks.size(), layers, form);
  std::printf("  file %zu bytes; weights %zu values = %zu bytes fp32, %zu fp16, %zu int8\n", bytes.size(), weights,
              4 * weights, 2 * weights, weights);
  std::printf("  this %s's weights fit a 2 MB-flash part: fp32 %s, fp16 %s, int8 %s (weights alone; code adds ~10 kB)\n",
              form, 4 * weights <= kFlashBytes ? "yes" : "no", 2 * weights <= kFlashBytes ? "yes" : "no",
              weights <= kFlashBytes ? "yes" : "no");
  std::printf("  arena: %zu bytes for 1 vehicle, %zu for 8 (scratch %llu)\n", arena1, arena8,
              static_cast<unsigned long long>(f.info().scratch_arena_bytes));
  std::printf("  multiply-adds per forecast: %.0f (%u kernel calls)\n", macs, f.last_work().kernel_calls);
  std::printf("  Cortex-M7 ESTIMATE, %s: %.0f-%.0f Mcycles per forecast = %.0f-%.0f ms at %.0f MHz\n", form,
              macs * kCyclesPerMacLow / 1e6, macs * kCyclesPerMacHigh / 1e6, macs * kCyclesPerMacLow / kClockHz * 1e3,
              macs * kCyclesPerMacHigh / kClockHz * 1e3, kClockHz / 1e6);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int rc = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    try {
      if (a == "--paper") {
        rc |= Report("paper CNN (7 conv 24..1024, kernel 3, dense 256/128/64, joint 25 steps)",
                     trajcast::formats::BuildModelFile(trajcast::testing::PaperJointModel()));
      } else {
        std::ifstream in(a, std::ios::binary);
        if (!in) throw std::runtime_error("cannot open");
        rc |= Report(a.c_str(), std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {}));
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", a.c_str(), e.what());
      rc = 1;
    }
  }
  if (argc < 2) std::fprintf(stderr, "usage: %s [--paper] [FILE.tcm ...]\n", argv[0]);
  return argc < 2 ? 2 : rc;
}
