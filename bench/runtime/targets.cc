// The targets of bench/runtime, each read from this run's medians: folded fp32 >= 15x faster than
// oneDNN and each reduced precision >= 30x (1 vehicle, warm, linear); ForecastAll(16) >= 1.5x
// cheaper per vehicle than 16 single forecasts (each form); ReLU layers within 25 % of oneDNN;
// warm p99 <= 1.5 x median for every trajcast row. They are set for kernel 3; kernel-5 lines are
// printed and marked as not targets.
#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include "bench/runtime/results.h"

namespace trajcast::bench {
namespace {

const Row* FindRow(const std::vector<Row>& rows, uint32_t k, const char* act, uint32_t veh, const char* cache,
                   const char* key) {
  for (const Row& r : rows)
    if (r.model == "paper" && r.kernel == k && r.act == act && r.vehicles == veh && r.cache == cache && r.key == key &&
        r.status == "ok")
      return &r;
  return nullptr;
}

// oneDNN's median over the row's, 1 vehicle, warm, linear.
Target SpeedupTarget(const std::vector<Row>& rows, uint32_t k, const char* name, const char* key, double need) {
  const Row* dnn = FindRow(rows, k, "linear", 1, "warm", "onednn");
  const Row* ours = FindRow(rows, k, "linear", 1, "warm", key);
  Target t{name, k, "", "N/A"};
  if (dnn && ours) {
    const double x = dnn->stats.median / ours->stats.median;
    t.detail = Fmt("%.2fx", x) + " (oneDNN " + Fmt("%.1f", dnn->stats.median) + " us / trajcast " +
               Fmt("%.1f", ours->stats.median) + " us), need >= " + Fmt("%.0fx", need);
    t.result = x >= need ? "PASS" : "FAIL";
  } else {
    t.detail = std::string("not measured (") + (dnn ? "" : "oneDNN ") + (ours ? "" : key) + " missing)";
  }
  return t;
}

// 16 single forecasts against one ForecastAll(16), per vehicle, warm.
Target BatchTarget(const std::vector<Row>& rows, uint32_t k, const char* form, const char* act) {
  const std::string all = std::string("trajcast.") + form + ".all";
  const std::string single = std::string("trajcast.") + form + ".single";
  const Row* a = FindRow(rows, k, act, 16, "warm", all.c_str());
  const Row* s = FindRow(rows, k, act, 16, "warm", single.c_str());
  Target t{std::string("ForecastAll(16) vs 16 Forecast, ") + form + ", " + act + ", warm", k, "", "N/A"};
  if (a && s) {
    const double x = s->stats.median / a->stats.median;
    t.detail = Fmt("%.2fx cheaper per vehicle", x) + " (" + Fmt("%.1f", a->stats.median / 16) + " vs " +
               Fmt("%.1f", s->stats.median / 16) + " us/vehicle), need >= 1.5x";
    t.result = x >= 1.5 ? "PASS" : "FAIL";
  } else {
    t.detail = "not measured";
  }
  return t;
}

Target ReluTarget(const std::vector<Row>& rows, uint32_t k) {
  const Row* dnn = FindRow(rows, k, "relu", 1, "warm", "onednn");
  const Row* ours = FindRow(rows, k, "relu", 1, "warm", "trajcast.layers.all");
  Target t{"ReLU (layers) within 25% of oneDNN, 1 vehicle, warm", k, "", "N/A"};
  if (dnn && ours) {
    const double x = ours->stats.median / dnn->stats.median;
    t.detail = Fmt("trajcast / oneDNN = %.2f", x) + " (" + Fmt("%.1f", ours->stats.median) + " vs " +
               Fmt("%.1f", dnn->stats.median) + " us), need <= 1.25";
    t.result = x <= 1.25 ? "PASS" : "FAIL";
  } else {
    t.detail = "not measured";
  }
  return t;
}

// The worst warm p99 / median of the trajcast rows, beside the machine's floor at that median and
// the fraction of runs the measured stall rate predicts to be slow.
Target JitterTarget(const std::vector<Row>& rows, uint32_t k, const Stalls& stalls_after) {
  const Row* worst = nullptr;
  for (const Row& r : rows)
    if (r.model == "paper" && r.kernel == k && r.cache == "warm" && r.status == "ok" &&
        r.key.rfind("trajcast.", 0) == 0 &&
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
  return t;
}

}  // namespace

std::vector<Target> EvaluateTargets(const std::vector<Row>& rows, const std::vector<uint32_t>& kernels,
                                    const Stalls& stalls_after) {
  std::vector<Target> targets;
  for (uint32_t k : kernels) {
    const std::string note = k == 3 ? "" : " (kernel 5: not one of the issue's targets)";
    auto add = [&](Target t) {
      t.detail += note;
      targets.push_back(t);
    };
    add(SpeedupTarget(rows, k, "folded fp32 vs oneDNN, 1 vehicle, warm", "trajcast.folded.all", 15));
    add(SpeedupTarget(rows, k, "reduced precision (fp16) vs oneDNN, 1 vehicle, warm", "trajcast.fp16.all", 30));
    add(SpeedupTarget(rows, k, "reduced precision (int8) vs oneDNN, 1 vehicle, warm", "trajcast.int8.all", 30));
    for (const char* form : {"folded", "fp16", "int8", "layers"}) {
      for (const char* act : {"linear", "relu"}) {
        if (std::string(form) != "layers" && std::string(act) == "relu") continue;
        add(BatchTarget(rows, k, form, act));
      }
    }
    add(ReluTarget(rows, k));
    add(JitterTarget(rows, k, stalls_after));
  }
  return targets;
}

std::string Summary(const std::vector<Target>& targets, bool cold_ran, bool any_check_failed) {
  std::ostringstream tail;
  tail << "\n== targets (issue #9; ratios from this run) ==\n";
  for (const Target& t : targets)
    tail << "  " << (t.result == "N/A" ? "N/A " : t.result) << "  k" << t.kernel << "  " << t.name << ": " << t.detail
         << "\n";
  tail << "  cold-cache figures: " << (cold_ran ? "reported above" : "not run (--caches)") << "\n";
  tail << (any_check_failed ? "\nACCURACY CHECK FAILED for at least one row (see FAIL above)\n"
                            : "\nevery measured row matches the float64 reference within tolerance\n");
  return tail.str();
}

}  // namespace trajcast::bench
