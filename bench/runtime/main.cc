// bench/runtime: trajcast's runtime against every peer, in the same run, on the same weights and
// inputs (the paper's CNN, model.h). Run through bench/run_runtime_bench, which installs the
// peers and builds this.
//
//   runtime_bench [--seconds S] [--rounds R] [--min-iters N] [--kernels 3,5] [--acts linear,relu]
//                 [--vehicles 1,16] [--caches warm,cold] [--evict-mb 64] [--only KEY,KEY]
//                 [--clock wall|cpu] [--paths scalar,avx2,avx512] [--json PATH] [--pin CPU|none]
//                 [--mlock]
//
// Per case (kernel x activation x vehicles x cache) every row is prepared once (untimed), checked
// against the float64 reference, again after timing (a failure is printed and makes the exit status 1), then timed:
// R rounds, each giving every row S/R seconds of Runs in turn, so that load from other processes
// on a shared machine hits all rows alike. Warm: Runs back to back (the first of each round is
// not counted). Cold: before each Run, a buffer of --evict-mb MB (larger than L2 + L3) is
// written through, untimed.
// --pin CPU: the process runs on that CPU only (sched_setaffinity, before any peer starts a thread);
// --mlock: mlockall(current and future), so no page of the rows is reclaimed or faulted mid-run.
#include <sched.h>
#include <sys/mman.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/runtime/model.h"
#include "bench/runtime/peer.h"
#include "bench/runtime/timing.h"

namespace trajcast::bench {
namespace {

constexpr uint64_t kWeightSeed = 20261216;
constexpr uint64_t kInputSeed = 7;
constexpr double kTolFp32 = 1e-3;     // max abs error / max(1, max |reference|)
constexpr double kTolReduced = 3e-2;  // the same, for reduced-precision weights

struct Options {
  double seconds = 0.6;
  int rounds = 6;
  int min_iters = 5;
  std::vector<uint32_t> kernels{3, 5};
  std::vector<std::string> acts{"linear", "relu"};
  std::vector<uint32_t> vehicles{1, 16};
  std::vector<std::string> caches{"warm", "cold"};
  size_t evict_mb = 64;
  std::vector<std::string> only;
  std::string json = "runtime_bench.json";
  std::vector<std::string> paths;  // --paths: trajcast rows with a forced kernel path too
  bool cpu_clock = false;  // --clock cpu: ratios, GFLOP/s and targets from thread CPU time
  int pin = -1;            // --pin: the CPU to run on, -1 = wherever the scheduler puts it
  bool mlock = false;      // --mlock
};

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) if (!item.empty()) out.push_back(item);
  return out;
}

std::vector<uint32_t> SplitU(const std::string& s) {
  std::vector<uint32_t> out;
  for (const std::string& x : Split(s)) out.push_back(static_cast<uint32_t>(std::stoul(x)));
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
    if (a == "--seconds") o.seconds = std::stod(value());
    else if (a == "--rounds") o.rounds = std::max(1, std::stoi(value()));
    else if (a == "--min-iters") o.min_iters = std::max(1, std::stoi(value()));
    else if (a == "--kernels") o.kernels = SplitU(value());
    else if (a == "--acts") o.acts = Split(value());
    else if (a == "--vehicles") o.vehicles = SplitU(value());
    else if (a == "--caches") o.caches = Split(value());
    else if (a == "--evict-mb") o.evict_mb = std::stoul(value());
    else if (a == "--only") o.only = Split(value());
    else if (a == "--paths") o.paths = Split(value());
    else if (a == "--json") o.json = value();
    else if (a == "--clock") {
      const std::string c = value();
      if (c != "wall" && c != "cpu") throw std::runtime_error("--clock wall|cpu");
      o.cpu_clock = c == "cpu";
    }
    else if (a == "--pin") {
      const std::string c = value();
      o.pin = c == "none" ? -1 : std::stoi(c);
    }
    else if (a == "--mlock") o.mlock = true;
    else throw std::runtime_error("unknown option " + a + " (see the header of bench/runtime/main.cc)");
  }
  return o;
}

// ---- machine facts for the header ----
std::string Trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  size_t b = s.find_first_not_of(' ');
  return b == std::string::npos ? "" : s.substr(b);
}

std::string Command(const char* cmd) {
  std::string out;
  if (FILE* p = popen(cmd, "r")) {
    char buf[512];
    while (fgets(buf, sizeof buf, p)) out += buf;
    pclose(p);
  }
  return Trim(out);
}

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return Trim(line.substr(line.find(':') + 1));
  return "unknown";
}

std::string UtcNow() {
  std::time_t t = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

// ---- timing ----

// CPU time of this thread: excludes the time other processes held the core (not their effect
// on the caches). The wall clock is the figure; this one shows how much of it was preemption.
double ThreadCpuUs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}

class Evictor {
 public:
  explicit Evictor(size_t mb) : buf_(mb << 20, 1) {}
  void Evict() {  // write every cache line: dirty lines of the previous Run are pushed out too
    uint8_t* p = buf_.data();
    for (size_t i = 0; i < buf_.size(); i += 64) p[i] = static_cast<uint8_t>(p[i] + 1);
    sink_ += p[buf_.size() / 2];
  }
  size_t bytes() const { return buf_.size(); }
  uint64_t sink_ = 0;

 private:
  std::vector<uint8_t> buf_;
};

// ---- one row of the table ----
struct Row {
  uint32_t kernel = 0;
  std::string act;
  uint32_t vehicles = 0;
  std::string cache;
  std::string key, name;
  std::string status = "ok";  // ok | absent | error
  std::string reason;
  Stats stats;      // the clock chosen with --clock: ratios, GFLOP/s and targets use it
  Stats wall, cpu;  // both clocks
  double gflops = 0, ratio = 0, max_err = 0, tol = 0;
  bool check_ok = true;
  bool base = false;  // the trajcast row the ratios are taken against
};

struct Live {  // a prepared peer within one (model, batch)
  const PeerEntry* entry;
  std::unique_ptr<Peer> peer;
  std::vector<float> out;
  std::string status = "ok", reason;
  double max_err = 0, tol = 0;
  bool check_ok = true;
  std::map<std::string, std::vector<double>> wall, cpu;  // cache -> microseconds per Run
};

std::string Fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string JsonString(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (c == '\n') { o += "\\n"; continue; }
    o += c;
  }
  return o + "\"";
}

struct Target {
  std::string name;
  uint32_t kernel;
  std::string detail;
  std::string result;  // PASS | FAIL | N/A
};

int Main(int argc, char** argv) {
  const Options opt = Parse(argc, argv);
  std::string placement = "not pinned";
  if (opt.pin >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(opt.pin, &set);
    if (sched_setaffinity(0, sizeof(set), &set) != 0)
      throw std::runtime_error("--pin " + std::to_string(opt.pin) + ": sched_setaffinity failed: " + std::strerror(errno));
    placement = "pinned to CPU " + std::to_string(opt.pin);
  }
  if (opt.mlock) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) throw std::runtime_error(std::string("--mlock: mlockall failed: ") + std::strerror(errno));
    placement += ", mlockall";
  }
  std::vector<PeerEntry> entries;
  std::vector<PeerEntry> known = TrajcastPeers(opt.paths);
  for (auto fn : {OnednnPeers, XnnpackPeers, OrtPeers, TorchPeers, EigenPeers})
    for (PeerEntry& e : fn()) known.push_back(std::move(e));
  for (PeerEntry& e : known)
    if (opt.only.empty() ||
        std::any_of(opt.only.begin(), opt.only.end(), [&](const std::string& k) { return e.key.rfind(k, 0) == 0; }))
      entries.push_back(std::move(e));

  std::ostringstream head;
  const Model paper = PaperModel(3, Act::kLinear, kWeightSeed);
  head << "bench/runtime  " << UtcNow() << "\n"
       << "cpu: " << CpuModel() << ", " << sysconf(_SC_NPROCESSORS_ONLN) << " online, L2 "
       << sysconf(_SC_LEVEL2_CACHE_SIZE) / 1024 << " KiB, L3 " << sysconf(_SC_LEVEL3_CACHE_SIZE) / 1024
       << " KiB (as cpuid reports them; one core sees its own CCD's share of L3)\n"
       << "load: " << Command("uptime") << "\n"
       << "model: paper CNN, alpha 25, conv 24,32,64,128,256,512,1024 (same zero padding), global max pool, dense "
          "256,128,64, joint head 2x25; weights seed "
       << kWeightSeed << "\n"
       << "GFLOP/s = 2 x multiply-adds of the unfolded network with its padding taps (" << paper.MultiplyAdds()
       << " for k3, " << PaperModel(5, Act::kLinear, kWeightSeed).MultiplyAdds()
       << " for k5, per vehicle) / median; for folded trajcast rows it is an effective rate (eff)\n"
       << "one thread everywhere; " << opt.rounds << " rounds x " << Fmt("%.2f", opt.seconds / opt.rounds)
       << " s per row and case; cold = " << opt.evict_mb << " MB written through before each run\n"
       << "check: max abs error vs float64 reference <= tol x max(1, max|ref|), tol " << kTolFp32
       << " (fp32) / " << kTolReduced << " (reduced precision)\n"
       << "ratio = row median / median of the trajcast row marked * in the same case (peer/trajcast)\n"
       << "times: " << (opt.cpu_clock ? "thread CPU time (--clock cpu)" : "wall clock")
       << " per run; 'cpu med' is the median thread CPU time (wall minus the time other processes held the core)\n"
       << "placement: " << placement << " (--pin CPU, --mlock)\n";
  double load1 = 0;
  if (std::ifstream la("/proc/loadavg"); la >> load1, load1 > sysconf(_SC_NPROCESSORS_ONLN))
    head << "WARNING: load " << load1 << " > " << sysconf(_SC_NPROCESSORS_ONLN)
         << " cores: wall times include preemption (compare 'cpu med', or run with --clock cpu)\n";
  const Stalls stalls_before = MeasureStalls(1.0);
  head << "stalls: " << Describe(stalls_before) << "\n";
  std::fputs(head.str().c_str(), stdout);
  std::fflush(stdout);

  Evictor evictor(opt.evict_mb);
  std::vector<Row> rows;
  bool any_check_failed = false;

  for (uint32_t kernel : opt.kernels) {
    for (const std::string& act_name : opt.acts) {
      const Act act = act_name == "relu" ? Act::kRelu : Act::kLinear;
      const Model m = PaperModel(kernel, act, kWeightSeed);
      const uint32_t max_batch = *std::max_element(opt.vehicles.begin(), opt.vehicles.end());
      const std::vector<float> inputs = RandomInputs(m, max_batch, kInputSeed);
      const std::vector<double> ref = ReferenceForward(m, inputs, max_batch);
      for (uint32_t batch : opt.vehicles) {
        std::vector<float> in(inputs.begin(), inputs.begin() + size_t{batch} * m.alpha * 2);
        double ref_scale = 1.0;
        for (size_t i = 0; i < size_t{batch} * m.outputs(); ++i) ref_scale = std::max(ref_scale, std::fabs(ref[i]));
        std::vector<Live> live;
        // Compares a row's last output with the reference; called after the first run and again
        // after each timing pass (a peer whose state drifts across runs fails too).
        auto check = [&](Live& l, const char* when) {
          double max_err = 0;
          for (size_t i = 0; i < l.out.size(); ++i) {
            const double err = std::fabs(double{l.out[i]} - ref[i]);
            max_err = std::isnan(err) ? INFINITY : std::max(max_err, err);
          }
          l.max_err = std::max(l.max_err, max_err);
          if (max_err <= l.tol) return;
          l.check_ok = false;
          any_check_failed = true;
          std::fprintf(stderr, "CHECK FAILED (%s): %s, %s, %u vehicles: max abs error %.3g > %.3g\n", when,
                       l.peer->name().c_str(), m.name().c_str(), batch, max_err, l.tol);
        };
        for (const PeerEntry& e : entries) {
          Live l{&e, nullptr, {}, "ok", "", 0, 0, true, {}, {}};
          if (!e.make) {
            l.status = "absent";
            l.reason = e.absent;
            live.push_back(std::move(l));
            continue;
          }
          try {
            l.peer = e.make();
            if (!l.peer->Applies(m, batch)) continue;
            if (std::string why = l.peer->Prepare(m, batch); !why.empty()) {
              l.status = "absent";
              l.reason = why;
              l.peer.reset();
            } else {
              l.out.assign(size_t{batch} * m.outputs(), NAN);
              l.peer->Run(in.data(), l.out.data());
              l.tol = (l.peer->reduced_precision() ? kTolReduced : kTolFp32) * ref_scale;
              check(l, "first run");
            }
          } catch (const std::exception& ex) {
            l.status = "error";
            l.reason = ex.what();
            l.peer.reset();
          }
          live.push_back(std::move(l));
        }
        // ---- timing: rounds over the ready rows, each cache mode ----
        for (const std::string& cache : opt.caches) {
          const bool cold = cache == "cold";
          for (int r = 0; r < opt.rounds; ++r) {
            for (Live& l : live) {
              if (!l.peer) continue;
              try {
                const double budget = opt.seconds / opt.rounds;
                const int min_iters = (opt.min_iters + opt.rounds - 1) / opt.rounds;
                std::vector<double>& t = l.wall[cache];
                std::vector<double>& c = l.cpu[cache];
                if (!cold) l.peer->Run(in.data(), l.out.data());  // not counted
                double spent = 0;
                const auto wall0 = Clock::now();
                for (int it = 0; spent < budget || it < min_iters; ++it) {
                  if (cold) evictor.Evict();
                  const double c0 = ThreadCpuUs();
                  const auto t0 = Clock::now();
                  l.peer->Run(in.data(), l.out.data());
                  const auto t1 = Clock::now();
                  c.push_back(ThreadCpuUs() - c0);
                  const double us = std::chrono::duration<double, std::micro>(t1 - t0).count();
                  t.push_back(us);
                  spent += us * 1e-6;
                  if (std::chrono::duration<double>(t1 - wall0).count() > 4 * budget && it + 1 >= min_iters) break;
                }
              } catch (const std::exception& ex) {
                l.status = "error";
                l.reason = ex.what();
                l.peer.reset();
              }
            }
          }
          for (Live& l : live)
            if (l.peer) check(l, "after timing");
          // ---- rows of this case ----
          const size_t first = rows.size();
          for (Live& l : live) {
            Row row;
            row.kernel = kernel;
            row.act = act_name;
            row.vehicles = batch;
            row.cache = cache;
            row.key = l.entry->key;
            row.name = l.peer ? l.peer->name() : l.entry->label;
            row.status = l.status;
            row.reason = l.reason;
            row.max_err = l.max_err;
            row.tol = l.tol;
            row.check_ok = l.check_ok;
            if (l.status == "ok") {
              row.wall = Summarise(l.wall[cache]);
              row.cpu = Summarise(l.cpu[cache]);
              row.stats = opt.cpu_clock ? row.cpu : row.wall;
              row.gflops = 2.0 * double(m.MultiplyAdds()) * batch / (row.stats.median * 1e3);
            }
            rows.push_back(row);
          }
          const Row* base = nullptr;
          for (const char* k : {"trajcast.folded.all", "trajcast.layers.all"}) {
            for (size_t i = first; i < rows.size() && !base; ++i)
              if (rows[i].key == k && rows[i].status == "ok") base = &rows[i];
            if (base) break;
          }
          for (size_t i = first; i < rows.size(); ++i) {
            if (base && rows[i].status == "ok") rows[i].ratio = rows[i].stats.median / base->stats.median;
            rows[i].base = &rows[i] == base;
          }
          // print this case now, so a long run shows progress
          std::printf("\n== %s, %u vehicle%s, %s cache ==\n", m.name().c_str(), batch, batch > 1 ? "s" : "",
                      cache.c_str());
          std::printf("  %-44s %6s %10s %10s %10s %10s %9s %9s %8s %9s %s\n", "implementation", "n", "median us",
                      "p99 us", "max us", "cpu med", "us/veh", "GFLOP/s", "ratio", "max err", "check");
          for (size_t i = first; i < rows.size(); ++i) {
            const Row& w = rows[i];
            if (w.status != "ok") {
              std::printf("  %-44s %s: %s\n", w.name.c_str(), w.status.c_str(), w.reason.c_str());
              continue;
            }
            const bool folded = w.key.find("folded") != std::string::npos || w.key.find("fp16") != std::string::npos ||
                                w.key.find("int8") != std::string::npos;
            const std::string ratio = w.ratio > 0 ? Fmt("%7.2fx", w.ratio) : "       -";
            std::printf("  %-44s %6d %10.1f %10.1f %10.1f %10.1f %9.1f %5.1f%-4s %s %9.2g %s\n",
                        (w.name + (w.base ? " *" : "")).c_str(), w.stats.n, w.stats.median, w.stats.p99,
                        w.stats.max, w.cpu.median, w.stats.median / w.vehicles, w.gflops, folded ? " eff" : "", ratio.c_str(),
                        w.max_err, w.check_ok ? "ok" : "FAIL");
          }
          std::fflush(stdout);
        }
      }
    }
  }

  // ---- targets (issue #9) ----
  auto find = [&](uint32_t k, const char* act, uint32_t veh, const char* cache, const char* key) -> const Row* {
    for (const Row& r : rows)
      if (r.kernel == k && r.act == act && r.vehicles == veh && r.cache == cache && r.key == key && r.status == "ok")
        return &r;
    return nullptr;
  };
  std::vector<Target> targets;
  const Stalls stalls_after = MeasureStalls(1.0);
  for (uint32_t k : opt.kernels) {
    const std::string note = k == 3 ? "" : " (kernel 5: not one of the issue's targets)";
    auto speedup = [&](const char* name, const char* key, double need) {
      const Row* dnn = find(k, "linear", 1, "warm", "onednn");
      const Row* ours = find(k, "linear", 1, "warm", key);
      Target t{name, k, "", "N/A"};
      if (dnn && ours) {
        const double x = dnn->stats.median / ours->stats.median;
        t.detail = Fmt("%.2fx", x) + " (oneDNN " + Fmt("%.1f", dnn->stats.median) + " us / trajcast " +
                   Fmt("%.1f", ours->stats.median) + " us), need >= " + Fmt("%.0fx", need);
        t.result = x >= need ? "PASS" : "FAIL";
      } else {
        t.detail = std::string("not measured (") + (dnn ? "" : "oneDNN ") + (ours ? "" : key) + " missing)";
      }
      t.detail += note;
      targets.push_back(t);
    };
    speedup("folded fp32 vs oneDNN, 1 vehicle, warm", "trajcast.folded.all", 15);
    speedup("reduced precision (fp16) vs oneDNN, 1 vehicle, warm", "trajcast.fp16.all", 30);
    speedup("reduced precision (int8) vs oneDNN, 1 vehicle, warm", "trajcast.int8.all", 30);
    for (const char* form : {"folded", "fp16", "int8", "layers"}) {
      for (const char* act : {"linear", "relu"}) {
        if (std::string(form) != "layers" && std::string(act) == "relu") continue;
        const std::string all = std::string("trajcast.") + form + ".all";
        const std::string single = std::string("trajcast.") + form + ".single";
        const Row* a = find(k, act, 16, "warm", all.c_str());
        const Row* s = find(k, act, 16, "warm", single.c_str());
        Target t{std::string("ForecastAll(16) vs 16 Forecast, ") + form + ", " + act + ", warm", k, "", "N/A"};
        if (a && s) {
          const double x = s->stats.median / a->stats.median;
          t.detail = Fmt("%.2fx cheaper per vehicle", x) + " (" + Fmt("%.1f", a->stats.median / 16) + " vs " +
                     Fmt("%.1f", s->stats.median / 16) + " us/vehicle), need >= 1.5x";
          t.result = x >= 1.5 ? "PASS" : "FAIL";
        } else {
          t.detail = "not measured";
        }
        t.detail += note;
        targets.push_back(t);
      }
    }
    {
      const Row* dnn = find(k, "relu", 1, "warm", "onednn");
      const Row* ours = find(k, "relu", 1, "warm", "trajcast.layers.all");
      Target t{"ReLU (layers) within 25% of oneDNN, 1 vehicle, warm", k, "", "N/A"};
      if (dnn && ours) {
        const double x = ours->stats.median / dnn->stats.median;
        t.detail = Fmt("trajcast / oneDNN = %.2f", x) + " (" + Fmt("%.1f", ours->stats.median) + " vs " +
                   Fmt("%.1f", dnn->stats.median) + " us), need <= 1.25";
        t.result = x <= 1.25 ? "PASS" : "FAIL";
      } else {
        t.detail = "not measured";
      }
      t.detail += note;
      targets.push_back(t);
    }
    {
      const Row* worst = nullptr;
      for (const Row& r : rows)
        if (r.kernel == k && r.cache == "warm" && r.status == "ok" && r.key.rfind("trajcast.", 0) == 0 &&
            (!worst || r.stats.p99 / r.stats.median > worst->stats.p99 / worst->stats.median))
          worst = &r;
      Target t{"warm p99 <= 1.5 x median, every trajcast row", k, "", "N/A"};
      if (worst) {
        const double x = worst->stats.p99 / worst->stats.median;
        const Stats floor = JitterFloor(worst->stats.median, std::max(worst->stats.n, 2000));
        t.detail = Fmt("worst %.2f", x) + " (" + worst->name + ", " + worst->act + ", " +
                   std::to_string(worst->vehicles) + " veh, " + Fmt("%.2f%%", 100 * worst->stats.slow) +
                   " of runs over 1.5 x median); machine floor at that median: " +
                   Fmt("%.2f", floor.median > 0 ? floor.p99 / floor.median : 0) + " (a plain scalar loop of the same " +
                   "length, wall clock, " + Fmt("%.2f%%", 100 * floor.slow) + " of its runs over 1.5 x median); " +
                   "stalls at the end of the run: " + Describe(stalls_after) + ", so about " +
                   Fmt("%.2f%%", 100 * stalls_after.per_second * worst->stats.median * 1e-6) + " of runs of " +
                   Fmt("%.1f us", worst->stats.median) + " meet one";
        t.result = x <= 1.5 ? "PASS" : "FAIL";
      } else {
        t.detail = "not measured";
      }
      t.detail += note;
      targets.push_back(t);
    }
  }
  std::ostringstream tail;
  tail << "\n== targets (issue #9; ratios from this run) ==\n";
  for (const Target& t : targets)
    tail << "  " << (t.result == "N/A" ? "N/A " : t.result) << "  k" << t.kernel << "  " << t.name << ": " << t.detail
         << "\n";
  tail << "  cold-cache figures: " << (std::find(opt.caches.begin(), opt.caches.end(), "cold") != opt.caches.end()
                                           ? "reported above"
                                           : "not run (--caches)")
       << "\n";
  tail << (any_check_failed ? "\nACCURACY CHECK FAILED for at least one row (see FAIL above)\n"
                            : "\nevery measured row matches the float64 reference within tolerance\n");
  std::fputs(tail.str().c_str(), stdout);

  // ---- the JSON (bench/run_runtime_bench keeps the printed table beside it) ----
  {
    std::ofstream js(opt.json);
    js << "{\n  \"date_utc\": " << JsonString(UtcNow()) << ",\n  \"cpu\": " << JsonString(CpuModel())
       << ",\n  \"uptime\": " << JsonString(Command("uptime")) << ",\n  \"placement\": " << JsonString(placement) << ",\n  \"threads\": 1,\n  \"rounds\": " << opt.rounds
       << ",\n  \"clock\": " << (opt.cpu_clock ? "\"cpu\"" : "\"wall\"") << ",\n  \"seconds_per_row\": " << opt.seconds << ",\n  \"evict_mb\": " << opt.evict_mb
       << ",\n  \"stalls\": {\"before\": {\"per_second\": " << stalls_before.per_second << ", \"median_us\": "
       << stalls_before.median_us << ", \"p90_us\": " << stalls_before.p90_us << "}, \"after\": {\"per_second\": "
       << stalls_after.per_second << ", \"median_us\": " << stalls_after.median_us << ", \"p90_us\": " << stalls_after.p90_us
       << "}}"
       << ",\n  \"multiply_adds_per_vehicle\": {\"k3\": " << paper.MultiplyAdds()
       << ", \"k5\": " << PaperModel(5, Act::kLinear, kWeightSeed).MultiplyAdds() << "},\n  \"rows\": [\n";
    for (size_t i = 0; i < rows.size(); ++i) {
      const Row& r = rows[i];
      js << "    {\"kernel\": " << r.kernel << ", \"activation\": " << JsonString(r.act) << ", \"vehicles\": " << r.vehicles
         << ", \"cache\": " << JsonString(r.cache) << ", \"key\": " << JsonString(r.key)
         << ", \"name\": " << JsonString(r.name) << ", \"status\": " << JsonString(r.status);
      if (r.status == "ok")
        js << ", \"n\": " << r.stats.n << ", \"median_us\": " << r.stats.median << ", \"p99_us\": " << r.stats.p99
           << ", \"runs_over_1_5x_median\": " << r.stats.slow << ", \"max_us\": " << r.stats.max << ", \"mean_us\": " << r.stats.mean
           << ", \"wall_median_us\": " << r.wall.median << ", \"cpu_median_us\": " << r.cpu.median
           << ", \"cpu_p99_us\": " << r.cpu.p99
           << ", \"per_vehicle_us\": " << r.stats.median / r.vehicles << ", \"gflops\": " << r.gflops
           << ", \"ratio_to_trajcast\": " << r.ratio << ", \"trajcast_base\": " << (r.base ? "true" : "false")
           << ", \"max_abs_error\": " << r.max_err << ", \"tolerance\": " << r.tol
           << ", \"check\": " << (r.check_ok ? "\"pass\"" : "\"fail\"");
      else
        js << ", \"reason\": " << JsonString(r.reason);
      js << "}" << (i + 1 < rows.size() ? "," : "") << "\n";
    }
    js << "  ],\n  \"targets\": [\n";
    for (size_t i = 0; i < targets.size(); ++i)
      js << "    {\"kernel\": " << targets[i].kernel << ", \"name\": " << JsonString(targets[i].name)
         << ", \"result\": " << JsonString(targets[i].result) << ", \"detail\": " << JsonString(targets[i].detail)
         << "}" << (i + 1 < targets.size() ? "," : "") << "\n";
    js << "  ],\n  \"accuracy_ok\": " << (any_check_failed ? "false" : "true") << "\n}\n";
  }
  std::printf("\nJSON: %s\n", opt.json.c_str());
  return any_check_failed ? 1 : 0;
}

// OpenMP (oneDNN, libtorch, OpenBLAS) reads its thread count when the library loads, before
// main: re-execute once with the variables set, unless the caller set them.
void EnsureSingleThreadEnv(char** argv) {
  if (std::getenv("TRAJCAST_BENCH_REEXEC")) return;
  setenv("TRAJCAST_BENCH_REEXEC", "1", 1);
  bool changed = false;
  for (const char* v : {"OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"}) {
    const char* cur = std::getenv(v);
    if (!cur || std::strcmp(cur, "1") != 0) {
      setenv(v, "1", 1);
      changed = true;
    }
  }
  if (changed) {
    execv("/proc/self/exe", argv);
    std::perror("execv /proc/self/exe");  // go on in this process: the peers set threads too
  }
}

}  // namespace
}  // namespace trajcast::bench

int main(int argc, char** argv) {
  trajcast::bench::EnsureSingleThreadEnv(argv);
  try {
    return trajcast::bench::Main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "runtime_bench: %s\n", e.what());
    return 2;
  }
}
