// Cross-check with PyTorch: the same weights and windows go to tests/nn/torch_reference.py
// (torch.nn.Conv1d(padding='same'), max over time or a reshape to [time*channel], torch.nn.Linear,
// mse_loss or the ADE loss written in torch ops, torch.optim.Adam, all in float64), and its forward
// outputs, gradients (autograd) and Adam steps come back for comparison.
// Skips with a message when /usr/bin/python3 cannot import torch (apt-get install python3-torch).
#include <doctest/doctest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/skip.h"

#include "toolchain/nn/cnn.h"

namespace trajcast::nn {
namespace {

namespace fs = std::filesystem;

struct Case {
  std::string name;
  CnnConfig config;
  Eigen::Index batch = 3;
  int adam_steps = 3;
  AdamOptions adam;
  LossSpec loss;
};

Matrix RandomMatrix(Eigen::Index rows, Eigen::Index cols, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  Matrix m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = normal(rng);
  return m;
}

void WriteFloats(const fs::path& path, const float* data, size_t n) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(n * sizeof(float)));
  REQUIRE(out.good());
}

std::vector<double> ReadDoubles(const fs::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  REQUIRE_MESSAGE(in.good(), "missing " << path);
  const auto size = static_cast<size_t>(in.tellg());
  std::vector<double> v(size / sizeof(double));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(size));
  return v;
}

std::string Join(const std::vector<uint32_t>& v) {
  std::string s;
  for (uint32_t x : v) s += " " + std::to_string(x);
  return s;
}

// max |a - b| over a tensor, and max |b| (the reference's scale).
struct Diff {
  double max_err = 0, max_ref = 0;
};
Diff Compare(const float* ours, const double* ref, size_t n) {
  Diff d;
  for (size_t i = 0; i < n; ++i) {
    d.max_err = std::max(d.max_err, std::abs(static_cast<double>(ours[i]) - ref[i]));
    d.max_ref = std::max(d.max_ref, std::abs(ref[i]));
  }
  return d;
}

// The networks compared: the paper's, an even kernel with ReLU, a sequence shorter than the
// kernel, box inputs, kernel 1, then AdeAndFlattenCases.
std::vector<Case> MseCases() {
  std::vector<Case> cases;
  {
    Case c;
    c.name = "paper";  // 7 conv layers up to 1024 filters, kernel 3, linear, joint head
    cases.push_back(c);
  }
  {
    Case c;
    c.name = "kernel4_relu";
    c.config.filters = {8, 16};
    c.config.kernel = 4;
    c.config.dense = {12, 6};
    c.config.activation = Activation::kRelu;
    c.config.output_steps = 5;
    c.adam.lr = 1e-3f;
    cases.push_back(c);
  }
  {
    Case c;
    c.name = "short_sequence";  // 3 steps, kernel 5: both sides padded past the sequence
    c.config.filters = {6, 5};
    c.config.kernel = 5;
    c.config.dense = {};
    c.config.input_steps = 3;
    c.config.output_steps = 1;
    c.batch = 4;
    c.adam.lr = 1e-3f;
    cases.push_back(c);
  }
  {
    Case c;
    c.name = "box_inputs";  // 4 input channels per step (x, y, w, h), the --inputs xywh network
    c.config.filters = {8, 6};
    c.config.kernel = 3;
    c.config.dense = {7};
    c.config.input_steps = 9;
    c.config.input_channels = 4;
    c.config.output_steps = 4;
    c.config.activation = Activation::kRelu;
    c.adam.lr = 1e-3f;
    cases.push_back(c);
  }
  {
    Case c;
    c.name = "kernel1";
    c.config.filters = {7, 9};
    c.config.kernel = 1;
    c.config.dense = {5};
    c.config.input_steps = 10;
    c.config.output_steps = 2;
    c.adam.lr = 1e-3f;
    cases.push_back(c);
  }
  return cases;
}

// The ADE loss (per-axis and isotropic scales) and flatten heads, with and without conv layers.
std::vector<Case> AdeAndFlattenCases() {
  std::vector<Case> cases;
  Case ade;
  ade.name = "ade_per_axis";  // the default CNN's shape, smaller, with the ADE loss
  ade.config.filters = {8, 12};
  ade.config.dense = {10};
  ade.config.activation = Activation::kRelu;
  ade.config.output_steps = 6;
  ade.batch = 5;
  ade.adam.lr = 1e-3f;
  ade.loss.kind = LossKind::kAde;
  ade.loss.scale_x = 23.5f;
  ade.loss.scale_y = 4.25f;
  cases.push_back(ade);
  {
    Case c = ade;
    c.name = "flatten_ade_isotropic";
    c.config.pool = Pool::kFlatten;
    c.config.input_steps = 11;
    c.loss.scale_y = c.loss.scale_x;
    cases.push_back(c);
  }
  {
    Case c;
    c.name = "flatten_conv_mse";
    c.config.filters = {6, 5};
    c.config.kernel = 4;
    c.config.dense = {7};
    c.config.input_steps = 8;
    c.config.output_steps = 3;
    c.config.activation = Activation::kRelu;
    c.config.pool = Pool::kFlatten;
    c.adam.lr = 1e-3f;
    cases.push_back(c);
  }
  {
    Case c;
    c.name = "mlp_box_inputs_ade";  // flatten with no conv layer: an MLP on a 4-channel window
    c.config.filters = {};
    c.config.dense = {9, 6};
    c.config.input_steps = 7;
    c.config.input_channels = 4;
    c.config.output_steps = 4;
    c.config.activation = Activation::kRelu;
    c.config.pool = Pool::kFlatten;
    c.adam.lr = 1e-3f;
    c.loss.kind = LossKind::kAde;
    c.loss.scale_x = 3.0f;
    c.loss.scale_y = 0.5f;
    cases.push_back(c);
  }
  return cases;
}

std::vector<Case> TorchCases() {
  std::vector<Case> cases = MseCases();
  for (Case& c : AdeAndFlattenCases()) cases.push_back(std::move(c));
  return cases;
}

// What torch_reference.py reads for one case: config.txt, the float weights, inputs and targets.
void WriteCase(const fs::path& dir, const Case& c, Cnn& net, const Matrix& x, const Matrix& y) {
  fs::create_directories(dir);
  std::ofstream cfg(dir / "config.txt");
  cfg << "filters" << Join(c.config.filters) << "\nkernel " << c.config.kernel << "\ndense"
      << Join(c.config.dense) << "\ninput_steps " << c.config.input_steps << "\ninput_channels "
      << c.config.input_channels
      << "\noutput_steps " << c.config.output_steps << "\nactivation "
      << (c.config.activation == Activation::kRelu ? "relu" : "linear") << "\nbatch "
      << c.batch << "\nadam_steps " << c.adam_steps << "\n";
  cfg.precision(9);
  cfg << "lr " << c.adam.lr << "\nbeta1 " << c.adam.beta1 << "\nbeta2 " << c.adam.beta2
      << "\neps " << c.adam.eps << "\npool " << PoolName(c.config.pool) << "\n";
  if (c.loss.kind == LossKind::kAde) {
    cfg << "loss ade " << c.loss.scale_x << " " << c.loss.scale_y << " " << kAdeEps << "\n";
  }
  cfg.close();
  std::vector<float> flat;
  for (const ParamView& p : net.Parameters()) flat.insert(flat.end(), p.data, p.data + p.size);
  WriteFloats(dir / "params.bin", flat.data(), flat.size());
  WriteFloats(dir / "inputs.bin", x.data(), static_cast<size_t>(x.size()));
  WriteFloats(dir / "targets.bin", y.data(), static_cast<size_t>(y.size()));
}

// Forward, loss, gradients and Adam steps of one case against torch's results in dir.
void CheckCase(const fs::path& dir, const Case& c, Cnn& net, const Matrix& x, const Matrix& y) {
  INFO("case " << c.name);
  // Forward: float against float64 torch from the same float weights.
  const Matrix out = net.Forward(x);
  const std::vector<double> ref_out = ReadDoubles(dir / "forward.bin");
  REQUIRE(ref_out.size() == static_cast<size_t>(out.size()));
  const Diff fwd = Compare(out.data(), ref_out.data(), ref_out.size());
  MESSAGE(c.name << " forward: max |ours - torch| = " << fwd.max_err << " (max |out| "
                 << fwd.max_ref << ")");
  CHECK(fwd.max_err <= 1e-5 * fwd.max_ref);

  // Loss and gradients, tensor by tensor.
  const double loss = net.LossAndGradients(x, y, c.loss);
  double ref_loss = 0;
  std::ifstream(dir / "loss.txt") >> ref_loss;
  CHECK(loss == doctest::Approx(ref_loss).epsilon(1e-5));
  const std::vector<double> ref_grads = ReadDoubles(dir / "grads.bin");
  REQUIRE(ref_grads.size() == net.num_parameters());
  size_t offset = 0;
  double worst = 0;
  for (const ParamView& g : net.Gradients()) {
    const Diff d = Compare(g.data, ref_grads.data() + offset, g.size);
    offset += g.size;
    INFO(g.name << ": max |ours - torch| = " << d.max_err << ", max |torch| = " << d.max_ref);
    CHECK(d.max_ref > 0);
    CHECK(d.max_err <= 1e-4 * d.max_ref);
    worst = std::max(worst, d.max_err / (d.max_ref + 1e-30));
  }
  MESSAGE(c.name << " gradients: worst tensor max|ours - torch| / max|torch| = " << worst);

  // Adam: the same steps as torch.optim.Adam. Each step moves a weight by about lr, so the
  // comparison is in units of lr.
  for (int s = 0; s < c.adam_steps; ++s) net.TrainStep(x, y, c.adam, c.loss);
  const std::vector<double> ref_after = ReadDoubles(dir / "params_after.bin");
  REQUIRE(ref_after.size() == net.num_parameters());
  offset = 0;
  double worst_adam = 0;
  for (const ParamView& p : net.Parameters()) {
    const Diff d = Compare(p.data, ref_after.data() + offset, p.size);
    offset += p.size;
    worst_adam = std::max(worst_adam, d.max_err);
  }
  MESSAGE(c.name << " after " << c.adam_steps << " Adam steps: max |ours - torch| = "
                 << worst_adam << " (lr " << c.adam.lr << ")");
  CHECK(worst_adam <= 2e-2 * c.adam.lr * c.adam_steps);
}

TEST_SUITE("nn.torch") {
  TEST_CASE("forward, gradients and Adam steps agree with PyTorch on the same weights") {
    const char* python = "/usr/bin/python3";
    if (!fs::exists(python)) {
      TRAJCAST_SKIP("torch", python << " not found");
    }
    const std::vector<Case> cases = TorchCases();
    const fs::path root = fs::temp_directory_path() /
                          ("trajcast_nn_torch_" + std::to_string(std::random_device{}()));
    fs::create_directories(root);
    std::vector<Cnn> nets;
    std::vector<Matrix> xs, ys;
    auto dir_of = [&](size_t i) { return root / (std::to_string(i) + "_" + cases[i].name); };
    for (size_t i = 0; i < cases.size(); ++i) {
      const Case& c = cases[i];
      nets.emplace_back(c.config, 100 + i);
      xs.push_back(RandomMatrix(c.batch, c.config.input_channels * c.config.input_steps, 200 + i));
      ys.push_back(RandomMatrix(c.batch, 2 * c.config.output_steps, 300 + i));
      WriteCase(dir_of(i), c, nets[i], xs[i], ys[i]);
    }
    const std::string script = std::string(TRAJCAST_SOURCE_DIR) + "/tests/nn/torch_reference.py";
    const std::string log = (root / "log.txt").string();
    const std::string cmd = std::string(python) + " " + script + " " + root.string() + " >" + log +
                            " 2>&1";
    const int status = std::system(cmd.c_str());
    std::stringstream log_text;
    log_text << std::ifstream(log).rdbuf();
    if (WIFEXITED(status) && WEXITSTATUS(status) == 3) {
      fs::remove_all(root);
      TRAJCAST_SKIP("torch", python << " cannot import torch (" << log_text.str() << ")");
    }
    REQUIRE_MESSAGE(status == 0, "torch_reference.py failed: " << log_text.str());
    MESSAGE(log_text.str());

    for (size_t i = 0; i < cases.size(); ++i) CheckCase(dir_of(i), cases[i], nets[i], xs[i], ys[i]);
    fs::remove_all(root);
  }
}

}  // namespace
}  // namespace trajcast::nn
