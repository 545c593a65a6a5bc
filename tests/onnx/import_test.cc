// `trajcast import onnx` on the command line: a good model is imported, checked and written; every
// bad input of make_models.py (bad.tsv) is refused with one line naming the file and the problem,
// exit 1, and no output file; --meta gives or contradicts the metadata_props keys.
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "formats/atomic_file.h"
#include "formats/model_file.h"
#include "tests/onnx/onnx_fixtures.h"
#include "tests/support/skip.h"
#include "tests/support/train_fixtures.h"
#include "toolchain/onnx/onnx.h"

namespace tx = trajcast::onnx_io;
namespace tf = trajcast::formats;
namespace fs = std::filesystem;
using trajcast::testing::OnnxModels;

namespace {

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string part; std::getline(in, part, sep);) out.push_back(part);
  return out;
}

}  // namespace

TEST_SUITE("onnx.import") {
  // The onnx_import fuzz target's first find: a metadata value that is neither JSON nor UTF-8
  // made the error message's JSON dump throw nlohmann's type_error (not a runtime_error, so the
  // CLI's handler missed it). Built here from WriteOnnx bytes, one byte of the value changed.
  TEST_CASE("a metadata value that is not UTF-8 is refused by key with a runtime_error, not thrown on") {
    const std::vector<uint8_t> good = tx::WriteOnnx(trajcast::testing::LayerFormVariants().front());
    const std::string key = "trajcast.input_std";
    std::vector<uint8_t> bad = good;
    auto at = std::search(bad.begin(), bad.end(), key.begin(), key.end());
    REQUIRE(at != bad.end());
    at = std::find(at + static_cast<std::ptrdiff_t>(key.size()), bad.end(), uint8_t('['));  // the value's JSON list
    REQUIRE(bad.end() - at > 2);
    at[1] = 0xd4;  // a lone UTF-8 lead byte: the same length, so the protobuf still parses
    CHECK_NOTHROW(tx::ReadOnnx(good, "good.onnx"));
    std::string message;
    try {
      tx::ReadOnnx(bad, "bad.onnx");
    } catch (const std::runtime_error& e) {
      message = e.what();
    }
    CAPTURE(message);
    CHECK(message.find("bad.onnx") != std::string::npos);
    CHECK(message.find(key) != std::string::npos);
  }

  TEST_CASE("each bad input is refused in one line naming the file and the problem, exit 1, nothing written") {
    const std::string missing = trajcast::testing::OnnxModelsMissing();
    if (!missing.empty()) TRAJCAST_SKIP(missing, "make_models.py needs PyTorch and python3-onnx for /usr/bin/python3");
    const fs::path dir = trajcast::testing::FreshTempDir("onnx", "bad");
    size_t cases = 0;
    for (const std::string& row : trajcast::testing::Lines(OnnxModels() / "bad.tsv")) {
      const std::vector<std::string> f = Split(row, '\t');
      REQUIRE(f.size() == 4u);
      CAPTURE(f[0]);
      const fs::path model = OnnxModels() / "bad" / f[1], out = dir / (f[0] + ".tcm");
      std::string args = "import onnx --model " + model.string() + " --out " + out.string();
      if (f[2] != "-") args += " --meta " + (OnnxModels() / "bad" / f[2]).string();
      const trajcast::testing::CliRun r = trajcast::testing::RunTrajcast(args, dir);
      CAPTURE(r.err);
      CHECK(r.exit_code == 1);
      CHECK(r.err.rfind("trajcast: error: " + model.string() + ": ", 0) == 0);
      CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
      for (const std::string& word : Split(f[3], '|')) CHECK(r.err.find(word) != std::string::npos);
      CHECK_FALSE(fs::exists(out));
      MESSAGE(f[0] << ": " << r.err.substr(0, r.err.size() - 1));
      ++cases;
    }
    CHECK(cases >= 17u);
    for (const auto& e : fs::directory_iterator(dir)) {  // no temporary left behind either
      CHECK((e.path().filename() == "cli.out" || e.path().filename() == "cli.err"));
    }
    fs::remove_all(dir);
  }

  TEST_CASE("a PyTorch export imports through the CLI: read, fold, check against the graph, write") {
    const std::string missing = trajcast::testing::OnnxModelsMissing();
    if (!missing.empty()) TRAJCAST_SKIP(missing, "make_models.py needs PyTorch and python3-onnx for /usr/bin/python3");
    const fs::path dir = trajcast::testing::FreshTempDir("onnx", "cli");
    for (const char* name : {"o17_linear_max_k5_joint_c4", "o11_relu_flatten_k3_independent_c2"}) {
      CAPTURE(name);
      const fs::path out = dir / (std::string(name) + ".tcm");
      const auto r = trajcast::testing::RunTrajcast("import onnx --model " + (OnnxModels() / (std::string(name) + ".onnx")).string() +
                                                        " --out " + out.string(), dir);
      CAPTURE(r.err);
      CHECK(r.exit_code == 0);
      CHECK(r.out.find("check: runtime") != std::string::npos);
      CHECK(r.out.find(": OK") != std::string::npos);
      CHECK((r.out.find("folded exactly") != std::string::npos) == (std::string(name).find("linear") != std::string::npos));
      MESSAGE(r.out);
      const tf::ModelSpec spec = tf::ParseModelFile(tf::ReadFileBytes(out.string()));
      CHECK(spec.provenance.method == "onnx_import");
      CHECK(spec.provenance.settings_json.find("onnx_sha256") != std::string::npos);
    }
    fs::remove_all(dir);
  }

  TEST_CASE("--meta gives the keys a file lacks, and an unknown or contradicted key is refused by name") {
    const std::string missing = trajcast::testing::OnnxModelsMissing();
    if (!missing.empty()) TRAJCAST_SKIP(missing, "make_models.py needs PyTorch and python3-onnx for /usr/bin/python3");
    const std::vector<uint8_t> with = trajcast::testing::FileBytes(OnnxModels() / "o14_relu_max_k3_independent_c4.onnx");
    const std::vector<uint8_t> without = trajcast::testing::FileBytes(OnnxModels() / "nometa.onnx");
    std::ifstream jf(OnnxModels() / "nometa.json");
    nlohmann::json meta = nlohmann::json::parse(jf);
    const tx::OnnxModel a = tx::ReadOnnx(with, "with"), b = tx::ReadOnnx(without, "without", &meta);
    CHECK(b.spec.strategy == a.spec.strategy);
    CHECK(b.spec.input_features == a.spec.input_features);
    CHECK(b.spec.normalization.input_std == a.spec.normalization.input_std);
    REQUIRE(b.spec.networks.size() == a.spec.networks.size());
    for (size_t j = 0; j < a.spec.networks.size(); ++j)
      for (size_t i = 0; i < a.spec.networks[j].layers.size(); ++i)
        CHECK(b.spec.networks[j].layers[i].weights == a.spec.networks[j].layers[i].weights);
    CHECK_THROWS_WITH_AS(tx::ReadOnnx(without, "without"), doctest::Contains("'trajcast.alpha': missing"), std::runtime_error);
    nlohmann::json typo = meta;
    typo["trajcast.alpah"] = 25;
    CHECK_THROWS_WITH_AS(tx::ReadOnnx(without, "without", &typo), doctest::Contains("'trajcast.alpah': unknown key"), std::runtime_error);
    const nlohmann::json agree{{"trajcast.strategy", "independent"}};  // the same value as the file's: fine
    CHECK_NOTHROW(tx::ReadOnnx(with, "with", &agree));
    const nlohmann::json differ{{"trajcast.strategy", "joint"}};
    CHECK_THROWS_WITH_AS(tx::ReadOnnx(with, "with", &differ), doctest::Contains("'trajcast.strategy': contradictory"), std::runtime_error);
    nlohmann::json steps = meta;
    steps["trajcast.beta"] = 45;
    CHECK_THROWS_WITH_AS(tx::ReadOnnx(without, "without", &steps), doctest::Contains("'trajcast.beta'"), std::runtime_error);
  }
}
