// What the ONNX cases share: the models make_models.py wrote (fixture onnx_models), whether they
// are there (else the requirement to skip on), the layer-form models written as ONNX, and the CLI
// run with its stderr.
#ifndef TRAJCAST_TESTS_ONNX_ONNX_FIXTURES_H_
#define TRAJCAST_TESTS_ONNX_ONNX_FIXTURES_H_

#include <nlohmann/json.hpp>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/model_fixtures.h"
#include "tests/support/train_fixtures.h"
#include "toolchain/onnx/onnx.h"
#include "toolchain/train/run.h"

namespace trajcast::testing {

inline std::filesystem::path OnnxModels() { return TRAJCAST_ONNX_MODELS; }

// "" when the models are there, else the requirement make_models.py named (torch or onnx).
inline std::string OnnxModelsMissing() {
  std::ifstream f(OnnxModels() / "SKIPPED");
  if (f) {
    std::string what;
    std::getline(f, what, '\t');
    return what;
  }
  return std::filesystem::exists(OnnxModels() / "matrix.tsv") ? "" : "torch";
}

inline std::vector<uint8_t> FileBytes(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

inline std::vector<std::string> Lines(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::vector<std::string> out;
  for (std::string line; std::getline(f, line);)
    if (!line.empty()) out.push_back(line);
  return out;
}

// The windows and PyTorch's float64 forecasts make_models.py stored beside <name>.onnx.
struct Expected {
  onnx_io::Windows windows;
  std::vector<double> forecasts;  // [count][2 * horizon] px
};
inline Expected LoadExpected(const std::string& name) {
  std::ifstream f(OnnxModels() / (name + ".json"));
  const nlohmann::json j = nlohmann::json::parse(f);
  Expected e;
  e.windows.count = j.at("count");
  e.windows.alpha = j.at("alpha");
  e.windows.channels = j.at("channels");
  e.windows.px = j.at("px").get<std::vector<float>>();
  e.forecasts = j.at("expected").get<std::vector<double>>();
  return e;
}

// Layer-form models WriteOnnx takes: every strategy x max pool / flatten x linear / ReLU (4 input
// channels for joint and independent ReLU, a constant-velocity residual for every third), and the
// trainer's default ensemble of 5.
inline std::vector<formats::ModelSpec> LayerFormVariants() {
  std::vector<formats::ModelSpec> out;
  for (Strategy st : {Strategy::kJoint, Strategy::kIndependent, Strategy::kIterative})
    for (formats::LayerKind pool : {formats::LayerKind::kGlobalMaxPool1D, formats::LayerKind::kFlatten})
      for (formats::Activation act : {formats::Activation::kLinear, formats::Activation::kRelu}) {
        SmallModelOptions o;
        o.strategy = st;
        o.pool = pool;
        o.activation = act;
        o.block = 5;
        o.box_inputs = st != Strategy::kIterative && act == formats::Activation::kRelu;  // iterative: (x, y) only
        o.seed = static_cast<uint32_t>(out.size() + 3);
        formats::ModelSpec s = SmallModel(o);
        if (out.size() % 3 == 1) {
          s.normalization.residual_base = formats::ResidualBase::kConstantVelocity;
          s.normalization.velocity_span = 3;
        }
        out.push_back(s);
      }
  out.push_back(DefaultTrainModel());  // an ensemble of 5, flatten, ReLU, residual
  return out;
}

struct CliRun {
  int exit_code = -1;
  std::string out, err;
};
// Runs `trajcast ARGS` in a shell, stdout and stderr to files under dir.
inline CliRun RunTrajcast(const std::string& args, const std::filesystem::path& dir) {
  const std::filesystem::path o = dir / "cli.out", e = dir / "cli.err";
  const std::string cmd = std::string(TRAJCAST_CLI_PATH) + " " + args + " > " + o.string() + " 2> " + e.string();
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  const std::vector<uint8_t> ob = FileBytes(o), eb = FileBytes(e);
  r.out.assign(ob.begin(), ob.end());
  r.err.assign(eb.begin(), eb.end());
  return r;
}

// A joint run of `trajcast train` small enough for a test (3 curved tracks of 100 frames, conv
// 4, 6, dense 8, one epoch, an ensemble of 2) in dir/run; returns its cnn_joint.ckpt.
inline std::string TrainSmallEnsemble(const std::filesystem::path& dir) {
  CurvedTracks tracks;
  tracks.tracks = 3;
  tracks.frames = 100;
  train::TrainSettings s;
  s.tracks = WriteCurvedTracks(dir, tracks);
  s.out = (dir / "run").string();
  s.stride = 25;
  s.strategies = {Strategy::kJoint};
  s.cnn.cnn.filters = {4, 6};
  s.cnn.cnn.dense = {8};
  s.cnn.epochs = 1;
  s.cnn.batch = 8;
  s.cnn.threads = 1;
  s.paper_row = false;
  s.bootstrap = 100;
  s.progress = false;
  s.plots = false;
  s.ensemble = 2;
  std::ostringstream log;
  train::RunTrain(s, log);
  return (dir / "run" / "cnn_joint.ckpt").string();
}

}  // namespace trajcast::testing

#endif  // TRAJCAST_TESTS_ONNX_ONNX_FIXTURES_H_
