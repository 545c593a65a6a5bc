// examples/pytorch as its README runs it: train_onnx.py on a tracks CSV (here the trainer tests'
// curved tracks, smaller than a synth scene), `trajcast import onnx` of what it wrote (the metadata
// inside the file), and firmware_sim replaying the imported model.
#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "formats/atomic_file.h"
#include "formats/model_file.h"
#include "tests/onnx/onnx_fixtures.h"
#include "tests/support/skip.h"
#include "tests/support/train_fixtures.h"

namespace fs = std::filesystem;

TEST_SUITE("onnx.example") {
  TEST_CASE("examples/pytorch trains and exports, trajcast imports it and firmware_sim replays it") {
    if (std::system("/usr/bin/python3 -c 'import torch' 2>/dev/null") != 0) {
      TRAJCAST_SKIP("torch", "examples/pytorch/train_onnx.py needs PyTorch for /usr/bin/python3");
    }
    const fs::path dir = trajcast::testing::FreshTempDir("onnx", "example");
    trajcast::testing::CurvedTracks spec;
    spec.sequences = 2;
    spec.tracks = 3;
    spec.frames = 120;
    const std::string tracks = trajcast::testing::WriteCurvedTracks(dir, spec);
    const std::string train = "/usr/bin/python3 " TRAJCAST_SOURCE_DIR "/examples/pytorch/train_onnx.py --tracks " + tracks +
                              " --out " + dir.string() + " --epochs 2 > " + (dir / "train.log").string() + " 2>&1";
    REQUIRE(std::system(train.c_str()) == 0);
    const auto r = trajcast::testing::RunTrajcast(
        "import onnx --model " + (dir / "model.onnx").string() + " --out " + (dir / "model.tcm").string(), dir);
    CAPTURE(r.err);
    REQUIRE(r.exit_code == 0);
    CHECK(r.out.find("folded exactly") != std::string::npos);  // the paper's network is linear
    const trajcast::formats::ModelSpec m = trajcast::formats::ParseModelFile(trajcast::formats::ReadFileBytes((dir / "model.tcm").string()));
    CHECK(m.provenance.method == "pytorch_paper_cnn");
    CHECK(m.provenance.training_data_sha256.size() == 64u);
    const std::string sim = std::string(TRAJCAST_FIRMWARE_SIM_PATH) + " --model " + (dir / "model.tcm").string() +
                            " --tracks " + tracks + " --fps 20 --quiet --report " + (dir / "sim.json").string();
    CHECK(std::system(sim.c_str()) == 0);
    CHECK(fs::exists(dir / "sim.json"));
    fs::remove_all(dir);
  }
}
