// What bench/runtime makes of its measurements: the rows of the table (main.cc measures and
// prints them), the targets read from those rows (targets.cc) and the JSON of both (json_out.cc).
#ifndef TRAJCAST_BENCH_RUNTIME_RESULTS_H_
#define TRAJCAST_BENCH_RUNTIME_RESULTS_H_

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/runtime/timing.h"

namespace trajcast::bench {

// One row of the table: one implementation in one case (kernel x activation x vehicles x cache).
struct Row {
  std::string model = "paper";  // Model::family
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

struct Target {
  std::string name;
  uint32_t kernel;
  std::string detail;
  std::string result;  // PASS | FAIL | N/A
};

inline std::string Fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// The targets of every kernel size in `kernels`, from this run's rows; stalls_after is the
// machine's stall rate measured after the last case (the p99 target is read against it).
std::vector<Target> EvaluateTargets(const std::vector<Row>& rows, const std::vector<uint32_t>& kernels,
                                    const Stalls& stalls_after);

// The lines after the table: every target, whether cold-cache cases ran, the accuracy verdict.
std::string Summary(const std::vector<Target>& targets, bool cold_ran, bool any_check_failed);

// The run's settings and machine facts, as the JSON's header records them.
struct RunFacts {
  std::string date_utc, cpu, uptime, placement;
  int rounds = 0;
  bool cpu_clock = false;
  double seconds_per_row = 0;
  size_t evict_mb = 0;
  Stalls stalls_before, stalls_after;
  uint64_t multiply_adds_k3 = 0, multiply_adds_k5 = 0;
};

// Writes the run (facts, every row, every target) as JSON to path.
void WriteJson(const std::string& path, const RunFacts& facts, const std::vector<Row>& rows,
               const std::vector<Target>& targets, bool accuracy_ok);

}  // namespace trajcast::bench

#endif  // TRAJCAST_BENCH_RUNTIME_RESULTS_H_
