// ONNX Runtime runs what trajcast writes as ONNX (issue 23: "opens in Netron and runs in ONNX
// Runtime"). onnxruntime-node (tests/onnx/package.json, its bundled CPU build; scripts/deps
// --browser installs it) runs each file through ort_run.js on normalised windows; its raw outputs
// must match the graph evaluated in double (EvaluateOnnx) and, denormalised as docs/ONNX.md says,
// the runtime's forecasts of the same model, within 1e-5 relative. Without node or
// onnxruntime-node the cases report skipped (needs onnxruntime).
#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "formats/atomic_file.h"
#include "formats/model_file.h"
#include "tests/onnx/onnx_fixtures.h"
#include "tests/support/model_fixtures.h"
#include "tests/support/skip.h"
#include "tests/support/train_fixtures.h"
#include "toolchain/onnx/onnx.h"
#include "toolchain/train/run.h"

namespace tx = trajcast::onnx_io;
namespace tf = trajcast::formats;
namespace fs = std::filesystem;
using trajcast::Strategy;

namespace {

constexpr double kTolerance = 1e-5;
constexpr size_t kWindows = 12;

// "" when node and onnxruntime-node are there (scripts/check-skips looks for the same two).
std::string OrtMissing() {
  if (std::system("command -v node >/dev/null 2>&1") != 0) return "node is not in PATH (scripts/deps --browser)";
  if (!fs::is_directory(fs::path(TRAJCAST_ONNX_SOURCE_DIR) / "node_modules" / "onnxruntime-node"))
    return "tests/onnx/node_modules/onnxruntime-node is not installed (scripts/deps --browser)";
  return "";
}

// The network input [count][C][T] of the windows, as docs/ONNX.md states the normalisation.
std::vector<float> Normalised(const tf::ModelSpec& s, const tx::Windows& w) {
  const auto& n = s.normalization;
  const size_t T = w.alpha, C = w.channels;
  std::vector<float> in;
  for (size_t r = 0; r < w.count; ++r) {
    const float* p = &w.px[r * T * C];
    for (size_t c = 0; c < C; ++c) {
      const double ref = c < 2 && n.relative_to_last ? p[(T - 1) * C + c] : 0.0;
      for (size_t t = 0; t < T; ++t)
        in.push_back(static_cast<float>((p[t * C + c] - ref - n.input_mean[c]) / n.input_std[c]));
    }
  }
  return in;
}

// Forecasts [count][2 * horizon] px from the raw outputs (every output's steps denormalised, the
// ensemble's members averaged), as docs/ONNX.md states it; of an iterative model the first step.
std::vector<double> Forecasts(const tf::ModelSpec& s, const tx::Windows& w,
                              const std::vector<std::vector<double>>& outputs) {
  const auto& n = s.normalization;
  const size_t T = w.alpha, C = w.channels, H = s.beta - s.alpha, K = s.ensemble_size;
  std::vector<double> out(w.count * 2 * H, 0.0);
  for (size_t j = 0; j < outputs.size(); ++j) {
    const tf::NetworkSpec& net = s.networks[j];
    const size_t F = 2 * net.output_steps;
    for (size_t r = 0; r < w.count; ++r) {
      const float* p = &w.px[r * T * C];
      for (size_t k = 0; k < F; ++k) {
        const size_t c = k % 2, step = net.first_step + k / 2;
        const double last = p[(T - 1) * C + c];
        double base = n.relative_to_last ? last : 0.0;
        if (n.residual_base == tf::ResidualBase::kConstantVelocity)
          base = last + static_cast<double>(step + 1) * (last - p[(T - 1 - n.velocity_span) * C + c]) / n.velocity_span;
        out[r * 2 * H + 2 * step + c] += (outputs[j][r * F + k] * n.output_std[c] + n.output_mean[c] + base) / K;
      }
    }
  }
  return out;
}

// Worst over windows and outputs of max |got - want| / max |want|, each row (window, output)
// apart; a NaN counts as infinitely wrong (std::max would drop it).
double WorstRaw(const std::vector<std::vector<double>>& got, const std::vector<std::vector<double>>& want,
                size_t count) {
  double worst = 0;
  for (size_t j = 0; j < want.size(); ++j) {
    const size_t F = want[j].size() / count;
    for (size_t r = 0; r < count; ++r) {
      double err = 0, scale = 0;
      for (size_t k = r * F; k < (r + 1) * F; ++k) {
        const double e = std::abs(got[j][k] - want[j][k]);
        err = std::isnan(e) ? INFINITY : std::max(err, e);
        scale = std::max(scale, std::abs(want[j][k]));
      }
      worst = std::max(worst, scale > 0 ? err / scale : err);
    }
  }
  return worst;
}

// "joint, flatten, relu" and the like, for the messages.
std::string Describe(const tf::ModelSpec& s) {
  const auto& layers = s.networks[0].layers;
  const bool flatten = std::any_of(layers.begin(), layers.end(),
                                   [](const tf::LayerSpec& l) { return l.kind == tf::LayerKind::kFlatten; });
  std::ostringstream o;
  o << tf::StrategyName(s.strategy) << ", " << (flatten ? "flatten" : "max pool") << ", "
    << (layers[0].activation == tf::Activation::kRelu ? "relu" : "linear") << ", "
    << s.normalization.input_mean.size() << " channels"
    << (s.ensemble_size > 1 ? ", ensemble of " + std::to_string(s.ensemble_size) : "")
    << (s.normalization.residual_base == tf::ResidualBase::kConstantVelocity ? ", constant-velocity residual" : "");
  return o.str();
}

struct OrtJob {
  std::string name;
  std::vector<uint8_t> onnx;  // written by WriteOnnx or read from the CLI's file
  std::vector<float> input;   // [count][C][T]
  size_t count = 0, channels = 0, steps = 0;
};

// Runs every job in one node process (ONNX Runtime loads once) and returns, per job, the outputs
// in the graph's order, each checked to be [count, F]. REQUIREs that ort_run.js succeeded.
std::vector<std::vector<std::vector<double>>> RunOrt(const std::vector<OrtJob>& jobs, const fs::path& dir) {
  nlohmann::json list = nlohmann::json::array();
  for (const OrtJob& j : jobs) {
    const fs::path model = dir / (j.name + ".onnx"), in = dir / (j.name + ".f32"), out = dir / (j.name + ".out.json");
    tf::WriteFileAtomically(model.string(), j.onnx);
    std::ofstream(in, std::ios::binary).write(reinterpret_cast<const char*>(j.input.data()),
                                              static_cast<std::streamsize>(j.input.size() * sizeof(float)));
    list.push_back({{"model", model.string()}, {"input", in.string()}, {"output", out.string()},
                    {"dims", {j.count, j.channels, j.steps}}});
  }
  std::ofstream(dir / "jobs.json") << list.dump();
  const fs::path script = fs::path(TRAJCAST_ONNX_SOURCE_DIR) / "ort_run.js";
  const std::string cmd = "node " + script.string() + " " + (dir / "jobs.json").string() + " > " +
                          (dir / "ort.out").string() + " 2> " + (dir / "ort.err").string();
  const int status = std::system(cmd.c_str());
  const std::vector<uint8_t> err = trajcast::testing::FileBytes(dir / "ort.err");
  const std::vector<uint8_t> out = trajcast::testing::FileBytes(dir / "ort.out");
  CAPTURE(std::string(err.begin(), err.end()));
  REQUIRE(status == 0);
  MESSAGE(std::string(out.begin(), out.end()));  // the onnxruntime-node version
  std::vector<std::vector<std::vector<double>>> results;
  for (const OrtJob& j : jobs) {
    std::ifstream f(dir / (j.name + ".out.json"));
    const nlohmann::json o = nlohmann::json::parse(f).at("outputs");
    std::vector<std::vector<double>> outputs;
    for (const nlohmann::json& t : o) {
      const std::vector<int64_t> dims = t.at("dims").get<std::vector<int64_t>>();
      CAPTURE(j.name);
      REQUIRE(dims.size() == 2);
      CHECK(dims[0] == static_cast<int64_t>(j.count));
      outputs.push_back(t.at("data").get<std::vector<double>>());
      REQUIRE(outputs.back().size() == j.count * static_cast<size_t>(dims[1]));
    }
    results.push_back(std::move(outputs));
  }
  return results;
}

// A job for `onnx` on kWindows windows of its model, and EvaluateOnnx's outputs on the same input.
OrtJob MakeJob(const std::string& name, const std::vector<uint8_t>& onnx, const tx::OnnxModel& m, const tx::Windows& w,
               std::vector<std::vector<double>>* reference) {
  OrtJob j{name, onnx, Normalised(m.spec, w), w.count, w.channels, w.alpha};
  const std::vector<double> input(j.input.begin(), j.input.end());  // the same float32 values
  *reference = tx::EvaluateOnnx(onnx, input, w.count, w.channels, w.alpha);
  return j;
}

}  // namespace

TEST_SUITE("onnx.ort") {
  TEST_CASE("ONNX Runtime runs WriteOnnx of every layer form as EvaluateOnnx and the runtime do, within 1e-5") {
    if (const std::string why = OrtMissing(); !why.empty()) TRAJCAST_SKIP("onnxruntime", why);
    const fs::path dir = trajcast::testing::FreshTempDir("onnx", "ort_layers");
    const std::vector<tf::ModelSpec> specs = trajcast::testing::LayerFormVariants();
    std::vector<OrtJob> jobs;
    std::vector<tx::Windows> windows;
    std::vector<std::vector<std::vector<double>>> reference;
    for (size_t i = 0; i < specs.size(); ++i) {
      const std::vector<uint8_t> bytes = tx::WriteOnnx(specs[i]);
      const tx::OnnxModel m = tx::ReadOnnx(bytes, "m" + std::to_string(i));
      windows.push_back(tx::MakeWindows(kWindows, m.spec.alpha, m.input_channels, static_cast<uint32_t>(i + 1)));
      reference.emplace_back();
      jobs.push_back(MakeJob("m" + std::to_string(i), bytes, m, windows.back(), &reference.back()));
    }
    // The control: one weight of model 0 moved by 0.01 must be seen (ORT against model 0's reference).
    tf::ModelSpec wrong = specs[0];
    wrong.networks[0].layers[0].weights[0] += 0.01f;
    jobs.push_back({"wrong", tx::WriteOnnx(wrong), jobs[0].input, jobs[0].count, jobs[0].channels, jobs[0].steps});
    const auto got = RunOrt(jobs, dir);
    for (size_t i = 0; i < specs.size(); ++i) {
      const tf::ModelSpec& s = specs[i];
      const std::string what = "m" + std::to_string(i) + " (" + Describe(s) + ")";
      CAPTURE(what);
      REQUIRE(got[i].size() == s.networks.size());  // one output per network, in file order
      for (size_t j = 0; j < s.networks.size(); ++j)
        CHECK(got[i][j].size() == kWindows * 2 * s.networks[j].output_steps);
      const double raw = WorstRaw(got[i], reference[i], kWindows);
      CHECK(raw <= kTolerance);
      const std::vector<float> rt = tx::RuntimeForecasts(tf::BuildModelFile(s), windows[i]);
      std::vector<double> ort = Forecasts(s, windows[i], got[i]);
      const bool iterative = s.strategy == Strategy::kIterative;
      if (iterative) {  // ORT ran the first step only: the later ones are the runtime's (no error, the
                        // horizon's scale), so the first step is held to what the others are held to
        const size_t per = rt.size() / kWindows;
        for (size_t k = 0; k < rt.size(); ++k)
          if (k % per >= 2) ort[k] = rt[k];
      }
      const tx::Comparison c = tx::Compare(rt, ort, windows[i]);
      CHECK(c.max_relative <= kTolerance);
      MESSAGE(what << ": ONNX Runtime vs EvaluateOnnx " << raw << ", runtime vs ONNX Runtime's forecasts "
                   << c.max_relative << std::string(iterative ? " (first step)" : ""));
    }
    const double control = WorstRaw(got.back(), reference[0], kWindows);
    MESSAGE("control (one weight + 0.01): " << control);
    CHECK(control > 10 * kTolerance);
    fs::remove_all(dir);
  }

  TEST_CASE("ONNX Runtime runs trajcast export --format onnx of a trained run as the runtime forecasts, within 1e-5") {
    if (const std::string why = OrtMissing(); !why.empty()) TRAJCAST_SKIP("onnxruntime", why);
    const fs::path dir = trajcast::testing::FreshTempDir("onnx", "ort_export");
    const std::string ckpt = trajcast::testing::TrainSmallEnsemble(dir);
    const fs::path onnx = dir / "cli.onnx", tcm = dir / "cli.tcm";
    const auto e =
        trajcast::testing::RunTrajcast("export --checkpoint " + ckpt + " --format onnx --out " + onnx.string(), dir);
    CAPTURE(e.err);
    REQUIRE(e.exit_code == 0);
    const std::string fp32 = "export --checkpoint " + ckpt + " --out " + tcm.string() + " --weights fp32";
    REQUIRE(trajcast::testing::RunTrajcast(fp32, dir).exit_code == 0);
    const std::vector<uint8_t> bytes = tf::ReadFileBytes(onnx.string());
    const tx::OnnxModel m = tx::ReadOnnx(bytes, "cli.onnx");  // its metadata: the normalisation used below
    REQUIRE(m.spec.ensemble_size == 2);
    const tx::Windows w = tx::MakeWindows(kWindows, m.spec.alpha, m.input_channels, 7);
    std::vector<std::vector<double>> reference;
    const auto got = RunOrt({MakeJob("cli", bytes, m, w, &reference)}, dir);
    REQUIRE(got[0].size() == 2);
    const double raw = WorstRaw(got[0], reference, kWindows);
    const std::vector<float> rt = tx::RuntimeForecasts(tf::ReadFileBytes(tcm.string()), w);
    const tx::Comparison c = tx::Compare(rt, Forecasts(m.spec, w, got[0]), w);
    MESSAGE("export --format onnx of a trained run: ONNX Runtime vs EvaluateOnnx " << raw
            << ", runtime (export --weights fp32) vs ONNX Runtime's forecasts " << c.max_relative);
    CHECK(raw <= kTolerance);
    CHECK(c.max_relative <= kTolerance);
    fs::remove_all(dir);
  }
}
