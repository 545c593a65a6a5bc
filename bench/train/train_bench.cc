// Training throughput of the paper's CNN (kernel 3, joint head): windows per second for one full
// step (forward, MSE backward, Adam), trajcast::nn::Cnn against PyTorch on the CPU with the same
// model, the same thread count, in the same run. The PyTorch peer (torch_train.py) runs as a
// subprocess in --serve mode so that our runs and torch's alternate, round by round: load from
// other processes on a shared machine then hits both alike. Figures are medians over rounds.
//
//   train_bench [--batches 3,32] [--threads N] [--seconds S] [--rounds R]
//               [--python /usr/bin/python3] [--script bench/train/torch_train.py] [--no-torch]
// The PyTorch peer is optional: when it cannot run, that is printed and only our figures appear.
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "toolchain/nn/cnn.h"

namespace {

using trajcast::nn::AdamOptions;
using trajcast::nn::Cnn;
using trajcast::nn::CnnConfig;
using trajcast::nn::Matrix;

struct Options {
  std::vector<int> batches{3, 32};
  uint32_t threads = 0;
  double seconds = 4.0;
  int rounds = 3;
  int min_steps = 10;
  std::string python = "/usr/bin/python3";
  std::string script = TRAJCAST_TORCH_TRAIN_SCRIPT;
  bool torch = true;
};

std::vector<int> ParseList(const std::string& s) {
  std::vector<int> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(std::stoi(item));
  return out;
}

Options Parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
      return argv[++i];
    };
    if (a == "--batches") o.batches = ParseList(value());
    else if (a == "--threads") o.threads = static_cast<uint32_t>(std::stoul(value()));
    else if (a == "--seconds") o.seconds = std::stod(value());
    else if (a == "--rounds") o.rounds = std::stoi(value());
    else if (a == "--min-steps") o.min_steps = std::stoi(value());
    else if (a == "--python") o.python = value();
    else if (a == "--script") o.script = value();
    else if (a == "--no-torch") o.torch = false;
    else throw std::runtime_error("unknown option " + a + " (see the header of train_bench.cc)");
  }
  if (o.threads == 0) o.threads = std::max(1u, std::thread::hardware_concurrency());
  return o;
}

// Our side: the paper's model, Adam lr 1e-4, a pool of random batches cycled like an epoch.
double MeasureOurs(int batch, uint32_t threads, double seconds, int min_steps) {
  Cnn net(CnnConfig{}, 1);
  net.set_num_threads(threads);
  constexpr int kPool = 16;
  std::mt19937_64 rng(7);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::vector<Matrix> xs, ys;
  for (int i = 0; i < kPool; ++i) {
    Matrix x(batch, 50), y(batch, 50);
    for (Eigen::Index j = 0; j < x.size(); ++j) x.data()[j] = normal(rng);
    for (Eigen::Index j = 0; j < y.size(); ++j) y.data()[j] = normal(rng);
    xs.push_back(std::move(x));
    ys.push_back(std::move(y));
  }
  const AdamOptions adam;
  for (int i = 0; i < 3; ++i) net.TrainStep(xs[i % kPool], ys[i % kPool], adam);
  const auto start = std::chrono::steady_clock::now();
  int n = 0;
  double elapsed = 0;
  float sink = 0;
  while (elapsed < seconds || n < min_steps) {
    sink += net.TrainStep(xs[n % kPool], ys[n % kPool], adam);
    ++n;
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  if (!(sink == sink)) std::printf("(loss became NaN)\n");
  return n * batch / elapsed;
}

// The PyTorch peer as a child process: commands on its stdin, answers on its stdout.
class TorchPeer {
 public:
  bool Start(const Options& o) {
    int to_child[2], from_child[2];
    if (pipe(to_child) != 0 || pipe(from_child) != 0) return false;
    pid_ = fork();
    if (pid_ < 0) return false;
    if (pid_ == 0) {
      dup2(to_child[0], STDIN_FILENO);
      dup2(from_child[1], STDOUT_FILENO);
      close(to_child[1]);
      close(from_child[0]);
      const std::string threads = std::to_string(o.threads);
      const std::string min_steps = std::to_string(o.min_steps);
      execl(o.python.c_str(), o.python.c_str(), o.script.c_str(), "--serve", "--threads",
            threads.c_str(), "--min-steps", min_steps.c_str(), static_cast<char*>(nullptr));
      std::printf("exec %s failed: %s\n", o.python.c_str(), std::strerror(errno));
      _exit(127);
    }
    close(to_child[0]);
    close(from_child[1]);
    in_ = fdopen(to_child[1], "w");
    out_ = fdopen(from_child[0], "r");
    banner_ = ReadLine();
    return banner_.rfind("torch ", 0) == 0;
  }
  const std::string& banner() const { return banner_; }

  // windows/s, or a negative value with the peer's answer in `error`.
  double Measure(int batch, const std::string& backend, double seconds, std::string* error) {
    std::fprintf(in_, "measure %d %s %g\n", batch, backend.c_str(), seconds);
    std::fflush(in_);
    const std::string line = ReadLine();
    const auto pos = line.find("windows_per_s ");
    if (pos == std::string::npos) {
      *error = line;
      return -1;
    }
    return std::stod(line.substr(pos + 14));
  }

  ~TorchPeer() {
    if (in_ != nullptr) {
      std::fprintf(in_, "quit\n");
      std::fclose(in_);
    }
    if (out_ != nullptr) std::fclose(out_);
    if (pid_ > 0) waitpid(pid_, nullptr, 0);
  }

 private:
  std::string ReadLine() {
    std::string s;
    char buf[512];
    while (std::fgets(buf, sizeof buf, out_) != nullptr) {
      s += buf;
      if (!s.empty() && s.back() == '\n') break;
    }
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
    return s;
  }

  pid_t pid_ = -1;
  FILE* in_ = nullptr;
  FILE* out_ = nullptr;
  std::string banner_;
};

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  try {
    o = Parse(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "train_bench: %s\n", e.what());
    return 2;
  }
  std::printf("train_bench: paper CNN (conv 24..1024, kernel 3, linear; dense 256/128/64; joint "
              "head 50), MSE + Adam(lr 1e-4)\n");
  std::printf("threads %u, %.1f s per measurement, %d rounds (medians), batches", o.threads,
              o.seconds, o.rounds);
  for (int b : o.batches) std::printf(" %d", b);
  std::printf("\n");

  TorchPeer peer;
  bool torch = false;
  if (o.torch) {
    torch = peer.Start(o);
    if (torch) {
      std::printf("peer: %s (script %s)\n", peer.banner().c_str(), o.script.c_str());
    } else {
      std::printf("peer: PyTorch not available (%s %s said: %s); our figures only\n",
                  o.python.c_str(), o.script.c_str(), peer.banner().c_str());
    }
  }
  const std::vector<std::string> backends{"mkldnn", "native"};
  std::map<int, std::vector<double>> ours;
  std::map<std::pair<int, std::string>, std::vector<double>> theirs;
  for (int r = 0; r < o.rounds; ++r) {
    for (int b : o.batches) {
      const double w = MeasureOurs(b, o.threads, o.seconds, o.min_steps);
      ours[b].push_back(w);
      std::printf("round %d batch %2d  trajcast %9.2f windows/s", r + 1, b, w);
      if (torch) {
        for (const std::string& backend : backends) {
          std::string error;
          const double t = peer.Measure(b, backend, o.seconds, &error);
          if (t < 0) {
            std::printf("\npeer error: %s\n", error.c_str());
            torch = false;
            break;
          }
          theirs[{b, backend}].push_back(t);
          std::printf("  torch/%s %9.2f", backend.c_str(), t);
        }
      }
      std::printf("\n");
      std::fflush(stdout);
    }
  }

  std::printf("\n%-6s %18s %18s %18s %14s\n", "batch", "trajcast [win/s]", "torch mkldnn",
              "torch native", "ratio vs best");
  for (int b : o.batches) {
    const double m = Median(ours[b]);
    std::printf("%-6d %18.2f", b, m);
    if (!theirs[{b, "mkldnn"}].empty() && !theirs[{b, "native"}].empty()) {
      const double t1 = Median(theirs[{b, "mkldnn"}]);
      const double t2 = Median(theirs[{b, "native"}]);
      std::printf(" %18.2f %18.2f %13.2fx\n", t1, t2, m / std::max(t1, t2));
    } else {
      std::printf(" %18s %18s %14s\n", "n/a", "n/a", "n/a");
    }
  }
  std::printf("ratio = trajcast / faster torch backend (> 1 means trajcast is faster)\n");
  return 0;
}
