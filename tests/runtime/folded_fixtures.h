// What the folded and batch suites of tests/runtime share: a forecaster with its model and arena,
// a smooth past track, and the paper model with an exporter's normalisation.
#ifndef TRAJCAST_TESTS_RUNTIME_FOLDED_FIXTURES_H_
#define TRAJCAST_TESTS_RUNTIME_FOLDED_FIXTURES_H_

#include <doctest/doctest.h>

#include <vector>

#include "tests/support/model_fixtures.h"
#include "trajcast/forecaster.h"

namespace trajcast::testing::runtime {

using formats::BuildModelFile;
using formats::ModelSpec;

struct Rig {
  AlignedBytes model;
  Arena arena;
  Forecaster f;
  size_t need = 0;
  Rig(const ModelSpec& spec, uint32_t vehicles, KernelPath path = KernelPath::kAuto)
      : model(BuildModelFile(spec)), arena(Need(model, vehicles)) {
    need = Need(model, vehicles);
    REQUIRE(f.Init(model.data(), model.size, arena.data(), arena.size, vehicles, path) == Status::kOk);
  }
  static size_t Need(const AlignedBytes& m, uint32_t vehicles) {
    size_t n = 0;
    REQUIRE(Forecaster::RequiredArenaBytes(m.data(), m.size, vehicles, &n) == Status::kOk);
    return n;
  }
  std::vector<float> Run(const std::vector<double>& past, uint32_t id = 1) {
    const uint32_t alpha = f.info().alpha;
    f.Remove(id);
    for (uint32_t t = 0; t < alpha; ++t) REQUIRE(f.Observe(id, t, float(past[2 * t]), float(past[2 * t + 1])) == Status::kOk);
    std::vector<float> out(2 * f.info().horizon);
    REQUIRE(f.Forecast(id, out.data(), out.size()) == Status::kOk);
    return out;
  }
};

inline std::vector<double> Past(uint32_t alpha, double x0, double y0, double vx = 3.0, double vy = -1.5) {
  std::vector<double> p;
  for (uint32_t t = 0; t < alpha; ++t) {
    p.push_back(x0 + vx * t + 0.05 * t * t);
    p.push_back(y0 + vy * t);
  }
  return p;
}

// The paper model with the normalisation an exporter writes.
inline ModelSpec Paper() {
  ModelSpec spec = trajcast::testing::PaperJointModel();
  // Absolute inputs of a few units and a wide output scale: the network's own output, not the
  // reference point, dominates the forecast, so the errors below are the network's.
  spec.normalization.relative_to_last = false;
  spec.normalization.input_mean = {640.0f, 360.0f};
  spec.normalization.input_std = {100.0f, 50.0f};
  spec.normalization.output_std = {300.0f, 100.0f};
  return spec;
}

}  // namespace trajcast::testing::runtime

#endif  // TRAJCAST_TESTS_RUNTIME_FOLDED_FIXTURES_H_
