// Host tool: writes golden_data.cc for cross/golden.h. Each case is a model built with
// formats::BuildModelFile, a fixed past, the float64 reference forecast and this host's float32
// runtime forecast. Usage: trajcast_make_golden OUT.cc
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "tests/support/model_fixtures.h"
#include "toolchain/export/fold.h"
#include "trajcast/forecaster.h"

namespace {

using trajcast::Strategy;
using trajcast::testing::SmallModel;
using trajcast::testing::SmallModelOptions;

struct Named {
  const char* name;
  trajcast::formats::ModelSpec spec;
  const char* tol = "kRelTol";  // the Case's rel_tol (cross/golden.h)
};

// The folded form, which the Cortex-M7 kernel set runs (kernels/cortex_m7/): a linear model folded
// with `weights` kernels (32 channels: Blocked16, and in the Cortex-M7 order TapPairs4 with int8
// dense); trimmed kernels (schema 1.7) unless `trim` is false. The expected forecast is the
// float64 reference of the file itself.
trajcast::formats::ModelSpec Folded(trajcast::formats::WeightType weights, uint32_t seed,
                                    std::vector<uint32_t> filters = {8, 16, 32}, uint32_t kernel = 3,
                                    uint32_t alpha = 12, bool trim = true) {
  SmallModelOptions o;
  o.activation = trajcast::formats::Activation::kLinear;
  o.alpha = alpha;
  o.beta = alpha + 8;
  o.kernel = kernel;
  o.filters = std::move(filters);
  o.dense = {16};
  o.seed = seed;
  trajcast::exporter::FoldOptions fo;
  fo.weights = weights;
  if (weights == trajcast::formats::WeightType::kInt8) fo.layout = trajcast::formats::WeightLayout::kTapPairs4;
  fo.trim_taps = trim;
  return trajcast::exporter::FoldModel(SmallModel(o), fo);
}

// A FoldedConvPool the exporter never writes (an even window: 4 taps, 1 left of t), random int8
// kernels in the Cortex-M7 order, so that kernel's even tap-pair counts run too (4 pairs inside,
// an interior run of 8 positions: two groups of three and one of two), then trimmed.
trajcast::formats::ModelSpec EvenWindow(uint32_t seed) {
  trajcast::formats::ModelSpec m = Folded(trajcast::formats::WeightType::kInt8, seed, {8, 32}, 3, 11, false);
  trajcast::formats::LayerSpec& f = m.networks[0].layers[0];
  const uint32_t steps = f.steps;
  const size_t kernels = 4, channels = f.out;
  f.window = 4;
  f.window_left = 1;
  f.kernel_of_step.assign(steps, 0);  // 0 inside; 1, 2, 3 the positions whose window leaves [0, steps)
  f.kernel_of_step[0] = 1;
  f.kernel_of_step[steps - 2] = 2;
  f.kernel_of_step[steps - 1] = 3;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> q(-127, 127);
  std::uniform_real_distribution<float> scale(0.001f, 0.02f), bias(-0.5f, 0.5f);
  f.weights_i8.resize(kernels * f.window * f.in * channels);
  for (int8_t& v : f.weights_i8) v = static_cast<int8_t>(q(rng));
  f.weight_scales.resize(kernels * channels);
  for (float& v : f.weight_scales) v = scale(rng);
  f.bias.resize(kernels * channels);
  for (float& v : f.bias) v = bias(rng);
  trajcast::exporter::TrimFoldedKernels(&f);
  return m;
}

std::vector<Named> Models() {
  std::vector<Named> m;
  SmallModelOptions o;
  m.push_back({"joint relu", SmallModel(o)});
  o.strategy = Strategy::kIndependent;
  o.activation = trajcast::formats::Activation::kLinear;
  o.relative = false;
  o.seed = 5;
  m.push_back({"independent linear absolute", SmallModel(o)});
  o = SmallModelOptions{};
  o.strategy = Strategy::kIterative;
  o.seed = 9;
  m.push_back({"iterative relu", SmallModel(o)});
  o = SmallModelOptions{};
  o.alpha = 2;
  o.beta = 5;
  o.kernel = 5;
  o.filters = {3};
  o.dense = {};
  o.seed = 11;
  m.push_back({"kernel wider than the window", SmallModel(o)});
  o = SmallModelOptions{};
  o.alpha = 25;
  o.beta = 50;
  o.filters = {16, 32, 64};
  o.dense = {64, 32};
  o.seed = 13;
  m.push_back({"paper-shaped joint relu, narrower", SmallModel(o)});
  // The same with its convs in the Blocked16 order, as trajcast export writes them (16, 32, 64
  // channels): the SIMD and Cortex-M7 blocked Conv1D kernels.
  trajcast::formats::ModelSpec packed = SmallModel(o);
  trajcast::exporter::PackConvLayers(&packed);
  m.push_back({"paper-shaped joint relu, narrower, blocked convs", packed});
  // Schema 1.6: Conv1D -> Flatten -> Dense, an MLP on the window, an ensemble of three members.
  o = SmallModelOptions{};
  o.pool = trajcast::formats::LayerKind::kFlatten;
  o.seed = 15;
  m.push_back({"conv flatten dense relu (1.6)", SmallModel(o)});
  o.filters = {};
  o.strategy = Strategy::kIndependent;
  o.seed = 17;
  m.push_back({"mlp independent relu (1.6)", SmallModel(o)});
  o = SmallModelOptions{};
  o.strategy = Strategy::kIterative;
  trajcast::formats::ModelSpec ensemble = SmallModel(o);
  for (uint32_t seed : {19u, 21u}) {
    o.seed = seed;
    const trajcast::formats::ModelSpec member = SmallModel(o);
    ensemble.networks.insert(ensemble.networks.end(), member.networks.begin(), member.networks.end());
  }
  ensemble.ensemble_size = 3;
  m.push_back({"ensemble of 3 iterative relu (1.6)", ensemble});
  using trajcast::formats::WeightType;
  m.push_back({"folded fp32, 32 channels blocked", Folded(WeightType::kFloat32, 23)});
  m.push_back({"folded fp16, 32 channels blocked", Folded(WeightType::kFloat16, 25)});
  m.push_back({"folded int8 tap pairs, int8 dense (1.6)", Folded(WeightType::kInt8, 27), "kRelTolInt16Inputs"});
  // Windows 5, 3 and 1: the Cortex-M7 kernel's other loop remainders and edge forms (5 and 3 tap
  // pairs per interior position, 2 at an edge, 1 on two positions that share no group).
  m.push_back({"folded int8 tap pairs, window 5 (1.6)", Folded(WeightType::kInt8, 31, {8, 32}), "kRelTolInt16Inputs"});
  m.push_back({"folded int8 tap pairs, window 3 (1.6)", Folded(WeightType::kInt8, 33, {32}), "kRelTolInt16Inputs"});
  m.push_back({"folded int8 tap pairs, window 1, alpha 2 (1.6)", Folded(WeightType::kInt8, 35, {8}, 1, 2),
               "kRelTolInt16Inputs"});
  m.push_back({"folded int8 tap pairs, even window 4 (1.6)", EvenWindow(37), "kRelTolInt16Inputs"});
  // Files of 1.6 and before store every kernel's whole window: still read on every path.
  m.push_back({"folded fp32 untrimmed (1.6)", Folded(WeightType::kFloat32, 39, {8, 16, 32}, 3, 12, false)});
  m.push_back({"folded int8 tap pairs untrimmed (1.6)", Folded(WeightType::kInt8, 41, {8, 16, 32}, 3, 12, false),
               "kRelTolInt16Inputs"});
  return m;
}

std::string Hex(const std::vector<uint8_t>& b) {
  std::string s;
  char buf[16];
  for (size_t i = 0; i < b.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s0x%02x", i % 16 ? "," : ",\n    ", b[i]);
    s += buf;
  }
  return s.empty() ? s : s.substr(1);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT.cc\n", argv[0]);
    return 2;
  }
  std::string out = "// Written by cross/make_golden.cc at build time; do not edit.\n#include \"cross/golden.h\"\n\n"
                    "namespace trajcast::golden {\nnamespace {\n";
  std::string table = "}  // namespace\n\nconst Case kCases[] = {\n";
  size_t index = 0;
  for (const Named& n : Models()) {
    const std::vector<uint8_t> bytes = trajcast::formats::BuildModelFile(n.spec);
    const uint32_t alpha = n.spec.alpha, horizon = n.spec.beta - n.spec.alpha;
    std::vector<float> past;
    std::vector<double> past_d;
    for (uint32_t t = 0; t < alpha; ++t) {
      const float x = 320.0f + 4.25f * static_cast<float>(t) + 0.0625f * static_cast<float>(t * t);
      const float y = 180.0f - 1.5f * static_cast<float>(t);
      past.insert(past.end(), {x, y});
      past_d.insert(past_d.end(), {double(x), double(y)});
    }
    const std::vector<double> expect = trajcast::testing::RefForecast(n.spec, past_d);
    trajcast::testing::AlignedBytes model(bytes);
    size_t need = 0;
    if (trajcast::Forecaster::RequiredArenaBytes(model.data(), model.size, 1, &need) != trajcast::Status::kOk) return 1;
    trajcast::testing::Arena arena(need);
    trajcast::Forecaster f;
    if (f.Init(model.data(), model.size, arena.data(), need, 1) != trajcast::Status::kOk) return 1;
    for (uint32_t t = 0; t < alpha; ++t) f.Observe(1, t, past[2 * t], past[2 * t + 1]);
    std::vector<float> host(2 * horizon);
    if (f.Forecast(1, host.data(), host.size()) != trajcast::Status::kOk) return 1;

    const std::string i = std::to_string(index++);
    out += "alignas(16) const uint8_t kModel" + i + "[] = {" + Hex(bytes) + "};\n";
    out += "const float kPast" + i + "[] = {";
    char buf[64];
    for (float v : past) std::snprintf(buf, sizeof buf, "%af,", double(v)), out += buf;  // exact
    out += "};\nconst double kExpect" + i + "[] = {";
    for (double v : expect) std::snprintf(buf, sizeof buf, "%.17g,", v), out += buf;
    out += "};\nconst float kHost" + i + "[] = {";
    for (float v : host) std::snprintf(buf, sizeof buf, "%af,", double(v)), out += buf;
    out += "};\n";
    table += "    {\"" + std::string(n.name) + "\", kModel" + i + ", sizeof kModel" + i + ", " + std::to_string(alpha) +
             ", " + std::to_string(horizon) + ", kPast" + i + ", kExpect" + i + ", kHost" + i + ", " + n.tol + "},\n";
  }
  out += table + "};\nconst size_t kNumCases = sizeof kCases / sizeof kCases[0];\n\n}  // namespace trajcast::golden\n";
  FILE* file = std::fopen(argv[1], "w");
  if (!file || std::fwrite(out.data(), 1, out.size(), file) != out.size() || std::fclose(file) != 0) return 1;
  return 0;
}
