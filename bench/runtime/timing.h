// How bench/runtime times runs and what it makes of them: the summary of a row's run times, and
// the two measurements of the machine itself that the p99 target is read against.
#ifndef TRAJCAST_BENCH_RUNTIME_TIMING_H_
#define TRAJCAST_BENCH_RUNTIME_TIMING_H_

#include <chrono>
#include <string>
#include <vector>

namespace trajcast::bench {

using Clock = std::chrono::steady_clock;

struct Stats {
  int n = 0;
  double median = 0, p99 = 0, max = 0, mean = 0;  // microseconds
  double slow = 0;  // fraction of runs above 1.5 x the median (what the p99 target counts)
};

// Nearest-rank p99, median, max, mean and the fraction over 1.5 x the median, of run times in us.
Stats Summarise(std::vector<double> us);

// The machine's own jitter at a given duration: a scalar loop with no memory traffic, calibrated
// to median_us, timed like a row. Its p99 / median is the floor any code of that length sees here
// (interrupts, the hypervisor taking the vCPU): a row at the floor has no jitter of its own.
Stats JitterFloor(double median_us, int samples);

// How often, and for how long, this thread stops running although it never yields: a loop that
// only reads the clock for `seconds`, counting gaps of more than 5 us between reads (interrupts,
// the hypervisor taking the vCPU). A run of T us meets one with probability about rate x T, and is
// over 1.5 x its median when the gap is longer than T / 2: the p99 target needs rate x T < 1 %.
struct Stalls {
  double per_second = 0, median_us = 0, p90_us = 0;
};

Stalls MeasureStalls(double seconds);
// "1303 stalls/s of median 17.9 us (p90 21.8 us; ...)".
std::string Describe(const Stalls& st);

}  // namespace trajcast::bench

#endif  // TRAJCAST_BENCH_RUNTIME_TIMING_H_
