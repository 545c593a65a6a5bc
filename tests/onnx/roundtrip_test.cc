// ONNX out and back: WriteOnnx of layer-form models (every strategy, pool and flatten, 2 and 4
// channels, the residual base, an ensemble) reads back with the same metadata and forecasts what
// the original model file does within 1e-5 relative on every kernel path; the written file passes
// onnx.checker (python3-onnx); `trajcast export --format onnx` of a trained run does the same.
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <string>

#include "formats/atomic_file.h"
#include "formats/model_file.h"
#include "tests/onnx/onnx_fixtures.h"
#include "tests/support/model_fixtures.h"
#include "tests/support/skip.h"
#include "tests/support/train_fixtures.h"
#include "toolchain/export/fold.h"
#include "toolchain/onnx/onnx.h"
#include "toolchain/train/run.h"

namespace tx = trajcast::onnx_io;
namespace tf = trajcast::formats;
namespace fs = std::filesystem;
using trajcast::Forecaster;
using trajcast::KernelPath;
using trajcast::Strategy;

namespace {

// The worst relative error of `imported` against `original` over every kernel path.
double WorstAgainst(const std::vector<uint8_t>& original, const std::vector<uint8_t>& imported, uint32_t channels) {
  const tf::ModelSpec s = tf::ParseModelFile(original);
  const tx::Windows w = tx::MakeWindows(12, s.alpha, channels, 5);
  double worst = 0;
  for (KernelPath path : trajcast::testing::KernelPaths()) {
    const std::vector<float> a = tx::RuntimeForecasts(original, w, path);
    const tx::Comparison c = tx::Compare(tx::RuntimeForecasts(imported, w, path), std::vector<double>(a.begin(), a.end()), w);
    worst = std::max(worst, c.max_relative);
  }
  return worst;
}

}  // namespace

TEST_SUITE("onnx.roundtrip") {
  TEST_CASE("WriteOnnx of every layer form reads back with its metadata and forecasts within 1e-5 of the original") {
    for (tf::ModelSpec spec : trajcast::testing::LayerFormVariants()) {
      spec.provenance.training_data_sha256 = "0123456789";  // digits only: must stay a string
      spec.provenance.settings_json = "{\"epochs\": 3}";
      spec.provenance.metrics = {{"test_ade", 12.5}};
      CAPTURE(tf::StrategyName(spec.strategy));
      CAPTURE(spec.networks[0].layers.size());
      const std::vector<uint8_t> original = tf::BuildModelFile(spec);
      const std::vector<uint8_t> bytes = tx::WriteOnnx(spec);
      const tx::OnnxModel back = tx::ReadOnnx(bytes, "written.onnx");
      CHECK(back.opset == tx::kWriteOpset);
      const tf::ModelSpec& b = back.spec;
      CHECK(b.alpha == spec.alpha);
      CHECK(b.beta == spec.beta);
      CHECK(b.strategy == spec.strategy);
      CHECK(b.ensemble_size == spec.ensemble_size);
      CHECK(b.normalization.input_mean == spec.normalization.input_mean);
      CHECK(b.normalization.output_std == spec.normalization.output_std);
      CHECK(b.normalization.residual_base == spec.normalization.residual_base);
      CHECK(b.normalization.velocity_span == spec.normalization.velocity_span);
      CHECK(b.provenance.training_data_sha256 == "0123456789");
      CHECK(b.provenance.settings_json == spec.provenance.settings_json);
      CHECK(b.provenance.metrics == spec.provenance.metrics);
      REQUIRE(b.networks.size() == spec.networks.size());
      for (size_t j = 0; j < b.networks.size(); ++j) {
        CHECK(b.networks[j].first_step == spec.networks[j].first_step);
        CHECK(b.networks[j].output_steps == spec.networks[j].output_steps);
        REQUIRE(b.networks[j].layers.size() == spec.networks[j].layers.size());
        for (size_t i = 0; i < b.networks[j].layers.size(); ++i) {
          CHECK(b.networks[j].layers[i].weights == spec.networks[j].layers[i].weights);  // exact: float in, float out
          CHECK(b.networks[j].layers[i].activation == spec.networks[j].layers[i].activation);
        }
      }
      std::vector<std::string> notes;
      const double err = WorstAgainst(original, tx::BuildModel(back, true, &notes), back.input_channels);
      CHECK(err <= 1e-5);
      // The layer form written Blocked16 by export reads back as the same numbers.
      tf::ModelSpec blocked = spec;
      trajcast::exporter::PackConvLayers(&blocked);
      CHECK(tx::WriteOnnx(blocked) == bytes);
    }
  }

  TEST_CASE("onnx.checker accepts what WriteOnnx writes") {
    if (!trajcast::testing::OnnxModelsMissing().empty() && trajcast::testing::OnnxModelsMissing() == "onnx") {
      TRAJCAST_SKIP("onnx", "python3-onnx is not importable by /usr/bin/python3");
    }
    if (std::system("/usr/bin/python3 -c 'import onnx' 2>/dev/null") != 0) {
      TRAJCAST_SKIP("onnx", "python3-onnx is not importable by /usr/bin/python3");
    }
    const fs::path dir = trajcast::testing::FreshTempDir("onnx", "checker");
    int i = 0;
    for (const tf::ModelSpec& spec : trajcast::testing::LayerFormVariants()) {
      const fs::path p = dir / ("m" + std::to_string(i++) + ".onnx");
      tf::WriteFileAtomically(p.string(), tx::WriteOnnx(spec));
      const std::string cmd = "/usr/bin/python3 -c 'import onnx, sys; onnx.checker.check_model(onnx.load(sys.argv[1]), "
                              "full_check=True)' " + p.string();
      CAPTURE(p.string());
      CHECK(std::system(cmd.c_str()) == 0);
    }
    fs::remove_all(dir);
  }

  TEST_CASE("trajcast export --format onnx of a trained run imports back within 1e-5 of its model file") {
    const fs::path dir = trajcast::testing::FreshTempDir("onnx", "export");
    const std::string ckpt = trajcast::testing::TrainSmallEnsemble(dir);
    const std::string onnx = (dir / "m.onnx").string(), tcm = (dir / "m.tcm").string(), back = (dir / "back.tcm").string();
    const auto e = trajcast::testing::RunTrajcast("export --checkpoint " + ckpt + " --format onnx --out " + onnx, dir);
    CAPTURE(e.err);
    REQUIRE(e.exit_code == 0);
    CHECK(e.out.find("round trip:") != std::string::npos);
    CHECK(trajcast::testing::RunTrajcast("export --checkpoint " + ckpt + " --out " + tcm + " --weights fp32", dir).exit_code == 0);
    const auto i = trajcast::testing::RunTrajcast("import onnx --model " + onnx + " --out " + back, dir);
    CAPTURE(i.err);
    REQUIRE(i.exit_code == 0);
    const std::vector<uint8_t> a = tf::ReadFileBytes(tcm), b = tf::ReadFileBytes(back);
    const tf::ModelSpec sa = tf::ParseModelFile(a), sb = tf::ParseModelFile(b);
    CHECK(sb.ensemble_size == sa.ensemble_size);
    CHECK(sb.provenance.training_data_sha256 == sa.provenance.training_data_sha256);
    const double err = WorstAgainst(a, b, 2);
    MESSAGE("export --format onnx -> import onnx vs export: worst relative error " << err);
    CHECK(err <= 1e-5);
    // --weights does not apply to the ONNX layer form: a usage error, nothing written.
    const auto u = trajcast::testing::RunTrajcast("export --checkpoint " + ckpt + " --format onnx --weights fp16 --out " + (dir / "u.onnx").string(), dir);
    CHECK(u.exit_code == 2);
    CHECK_FALSE(fs::exists(dir / "u.onnx"));
    fs::remove_all(dir);
  }
}
