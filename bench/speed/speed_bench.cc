// Development micro-benchmark of the runtime's forms and kernel paths on the paper model (random
// weights): layer-by-layer vs folded fp32 vs folded fp16, one vehicle vs ForecastAll of 16, and
// the ReLU model (layer path only), for every kernel path this build and CPU run. One thread,
// warm cache, median and p99 of repeated calls. The peer comparison is bench/runtime's job.
// Times are this thread's CPU time (CLOCK_THREAD_CPUTIME_ID), so that on a shared machine the
// time other processes hold the core is not counted; cache sharing still is.
//   speed_bench [reps]
#include <algorithm>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "formats/model_file.h"
#include "toolchain/export/fold.h"
#include "trajcast/forecaster.h"

namespace {

using namespace trajcast;

formats::ModelSpec Paper(formats::Activation act) {
  formats::ModelSpec spec;
  spec.alpha = 25;
  spec.beta = 50;
  formats::NetworkSpec n;
  n.output_steps = 25;
  n.layers = formats::CnnLayerShapes({24, 32, 64, 128, 256, 512, 1024}, 3, {256, 128, 64}, 25, act);
  std::mt19937 rng(7);
  for (auto& l : n.layers) {
    if (l.kind == formats::LayerKind::kGlobalMaxPool1D) continue;
    const size_t fan = l.kind == formats::LayerKind::kConv1D ? size_t{l.in} * l.kernel_size : l.in;
    const size_t count = fan * l.out;
    std::uniform_real_distribution<float> u(-1.0f / std::sqrt(float(fan)), 1.0f / std::sqrt(float(fan)));
    l.weights.resize(count);
    l.bias.resize(l.out);
    for (float& w : l.weights) w = u(rng);
    for (float& b : l.bias) b = u(rng);
  }
  spec.networks.push_back(std::move(n));
  spec.normalization.relative_to_last = true;
  spec.normalization.input_std = {40, 20};
  spec.normalization.output_std = {30, 10};
  return spec;
}

struct Timing {
  double median_us, p99_us, min_us;
};

Timing Measure(const formats::ModelSpec& spec, KernelPath path, uint32_t vehicles, int reps) {
  std::vector<uint8_t> bytes = formats::BuildModelFile(spec);
  std::vector<uint64_t> model((bytes.size() + 7) / 8);
  std::copy(bytes.begin(), bytes.end(), reinterpret_cast<uint8_t*>(model.data()));
  size_t need = 0;
  const uint8_t* m = reinterpret_cast<const uint8_t*>(model.data());
  if (Forecaster::RequiredArenaBytes(m, bytes.size(), vehicles, &need) != Status::kOk) std::abort();
  std::vector<uint64_t> arena(need / 8 + 2);
  Forecaster f;
  if (f.Init(m, bytes.size(), reinterpret_cast<uint8_t*>(arena.data()), need, vehicles, path) != Status::kOk) std::abort();
  for (uint32_t v = 0; v < vehicles; ++v)
    for (uint32_t t = 0; t < 25; ++t) f.Observe(v, t, 300.0f + 3.0f * t + 10.0f * v, 200.0f - 1.0f * t);
  std::vector<float> out(50 * vehicles);
  std::vector<ForecastEntry> entries(vehicles);
  std::vector<double> us;
  for (int r = 0; r < reps + 3; ++r) {
    timespec t0, t1;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t0);
    if (vehicles == 1) {
      f.Forecast(0, out.data(), out.size());
    } else {
      size_t n = 0;
      f.ForecastAll(entries.data(), entries.size(), out.data(), out.size(), &n);
    }
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t1);
    const double dt = double(t1.tv_sec - t0.tv_sec) * 1e6 + double(t1.tv_nsec - t0.tv_nsec) * 1e-3;
    if (r >= 3) us.push_back(dt / vehicles);
  }
  std::sort(us.begin(), us.end());
  return Timing{us[us.size() / 2], us[std::min(us.size() - 1, us.size() * 99 / 100)], us[0]};
}

}  // namespace

int main(int argc, char** argv) {
  const int reps = argc > 1 ? std::atoi(argv[1]) : 200;
  const formats::ModelSpec linear = Paper(formats::Activation::kLinear);
  const formats::ModelSpec relu = Paper(formats::Activation::kRelu);
  const formats::ModelSpec folded = exporter::FoldModel(linear);
  exporter::FoldOptions half_options;
  half_options.weights = formats::WeightType::kFloat16;
  const formats::ModelSpec half = exporter::FoldModel(linear, half_options);
  std::printf("paper model, one thread, warm cache; microseconds per vehicle (median / p99)\n");
  std::printf("%-8s %18s %18s %18s %18s %18s\n", "path", "layers fp32", "folded fp32", "folded fp16", "folded x16 batch",
              "relu layers");
  for (KernelPath p : {KernelPath::kScalar, KernelPath::kAvx2, KernelPath::kAvx512, KernelPath::kNeon}) {
    if (!Forecaster::KernelPathAvailable(p)) continue;
    const int slow = std::max(3, reps / (p == KernelPath::kScalar ? 50 : 10));
    const Timing a = Measure(linear, p, 1, slow), b = Measure(folded, p, 1, reps), c = Measure(half, p, 1, reps),
                 d = Measure(folded, p, 16, reps / 4 + 1), e = Measure(relu, p, 1, slow);
    std::printf("%-8s %8.1f / %7.1f %8.2f / %7.2f %8.2f / %7.2f %8.2f / %7.2f %8.1f / %7.1f\n",
                Forecaster::KernelPathName(p), a.median_us, a.p99_us, b.median_us, b.p99_us, c.median_us, c.p99_us,
                d.median_us, d.p99_us, e.median_us, e.p99_us);
    std::printf("%-8s minimum: %8.1f %8.2f %8.2f %8.2f %8.1f\n", "", a.min_us, b.min_us, c.min_us, d.min_us, e.min_us);
    std::printf("%-8s medians: layers/folded %.1fx, layers/fp16 %.1fx, single/batched %.2fx\n", "",
                a.median_us / b.median_us, a.median_us / c.median_us, b.median_us / d.median_us);
  }
  return 0;
}
