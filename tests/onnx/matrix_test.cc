// The Target of issue 23: every variant PyTorch 1.13 exports at opsets 11, 13, 14 and 17 (linear /
// ReLU, max pool / flatten, kernel 3 / 5, joint / independent, 2 / 4 input channels; written by
// make_models.py) imports, folds where linear, and forecasts within 1e-5 relative of PyTorch's own
// float64 forward on every kernel path of this host, folded and (linear ones) in layer form.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "formats/model_file.h"
#include "tests/onnx/onnx_fixtures.h"
#include "tests/support/model_fixtures.h"
#include "tests/support/skip.h"
#include "toolchain/onnx/onnx.h"

namespace tx = trajcast::onnx_io;
namespace tf = trajcast::formats;
using trajcast::Forecaster;
using trajcast::KernelPath;

namespace {

constexpr double kTolerance = 1e-5;

// Whether the model file holds the folded form (every network's first layer folded, or the
// linear Flatten stack as one matrix).
bool Folded(const std::vector<uint8_t>& file) {
  const tf::ModelSpec s = tf::ParseModelFile(file);
  for (const auto& n : s.networks) {
    const bool one_matrix = n.layers.size() == 2 && n.layers[0].kind == tf::LayerKind::kFlatten;
    if (n.layers[0].kind != tf::LayerKind::kFoldedConvPool && !one_matrix) return false;
  }
  return true;
}

void CheckOpset(int opset) {
  const std::string missing = trajcast::testing::OnnxModelsMissing();
  if (!missing.empty()) TRAJCAST_SKIP(missing, "make_models.py needs PyTorch and python3-onnx for /usr/bin/python3");
  const std::string prefix = "o" + std::to_string(opset) + "_";
  size_t cells = 0;
  for (const std::string& name : trajcast::testing::Lines(trajcast::testing::OnnxModels() / "matrix.tsv")) {
    if (name.rfind(prefix, 0) != 0) continue;
    CAPTURE(name);
    ++cells;
    const std::vector<uint8_t> bytes = trajcast::testing::FileBytes(trajcast::testing::OnnxModels() / (name + ".onnx"));
    const tx::OnnxModel model = tx::ReadOnnx(bytes, name);
    CHECK(model.opset == opset);
    const trajcast::testing::Expected e = trajcast::testing::LoadExpected(name);
    // The evaluator in double against PyTorch's float64 forward: the same numbers up to rounding.
    const std::vector<double> graph = tx::ReferenceForecasts(bytes, model, e.windows);
    double eval_err = 0;
    for (size_t k = 0; k < graph.size(); ++k) eval_err = std::max(eval_err, std::fabs(graph[k] - e.forecasts[k]));
    CHECK(eval_err < 1e-8);
    const bool linear = name.find("_linear_") != std::string::npos;
    double worst = 0, worst_px = 0;
    for (bool fold : {true, false}) {
      if (!fold && !linear) continue;  // a ReLU model has the layer form only
      std::vector<std::string> notes;
      const std::vector<uint8_t> file = tx::BuildModel(model, fold, &notes);
      CHECK(Folded(file) == (fold && linear));
      for (KernelPath path : trajcast::testing::KernelPaths()) {
        CAPTURE(Forecaster::KernelPathName(path));
        CAPTURE(fold);
        const tx::Comparison c = tx::Compare(tx::RuntimeForecasts(file, e.windows, path), e.forecasts, e.windows);
        CHECK(c.max_relative <= kTolerance);
        worst = std::max(worst, c.max_relative);
        worst_px = std::max(worst_px, c.max_abs_px);
      }
    }
    MESSAGE(name << ": worst relative error " << worst << " (" << worst_px << " px; evaluator vs PyTorch " << eval_err << " px)");
  }
  CHECK(cells == 32u);
}

}  // namespace

TEST_SUITE("onnx.matrix") {
  TEST_CASE("opset 11 exports of every variant forecast within 1e-5 of PyTorch float64 on every kernel path") { CheckOpset(11); }
  TEST_CASE("opset 13 exports of every variant forecast within 1e-5 of PyTorch float64 on every kernel path") { CheckOpset(13); }
  TEST_CASE("opset 14 exports of every variant forecast within 1e-5 of PyTorch float64 on every kernel path") { CheckOpset(14); }
  TEST_CASE("opset 17 exports of every variant forecast within 1e-5 of PyTorch float64 on every kernel path") { CheckOpset(17); }
}
