// Each op's prepare step: what it needs, from shapes alone (no weights, no values). The planner
// (planner.cc) sums these into the arena plan and the work count; nothing else computes either.
#ifndef TRAJCAST_RUNTIME_OPS_H_
#define TRAJCAST_RUNTIME_OPS_H_

#include <cstddef>
#include <cstdint>

namespace trajcast::internal {

struct OpNeeds {
  size_t output_floats;    // per vehicle: the activation this op writes
  uint64_t multiply_adds;  // per vehicle and call: what its eval step executes
  size_t packed_bytes;     // weights repacked into the arena: always 0 here (the exporter stores
                           // every op's weights in the order its kernels read them)
};

// Taps of a window of `window` taps starting `left` before t that land inside [0, steps), summed
// over t. Conv1D: window = K, left = (K - 1) / 2. The zero padding is skipped, not multiplied.
constexpr uint64_t ValidTaps(uint32_t steps, uint32_t window, uint32_t left) {
  uint64_t n = 0;
  for (int64_t t = 0; t < int64_t{steps}; ++t) {
    const int64_t b = int64_t{left} - t > 0 ? int64_t{left} - t : 0;
    const int64_t e = int64_t{steps} - t + left < int64_t{window} ? int64_t{steps} - t + left : int64_t{window};
    if (e > b) n += static_cast<uint64_t>(e - b);
  }
  return n;
}

constexpr OpNeeds PrepareConv1D(uint32_t steps, uint32_t in, uint32_t out, uint32_t kernel) {
  return OpNeeds{size_t{steps} * out, ValidTaps(steps, kernel, (kernel - 1) / 2) * in * out, 0};
}
constexpr OpNeeds PrepareDense(uint32_t in, uint32_t out) { return OpNeeds{out, uint64_t{in} * out, 0}; }
constexpr OpNeeds PrepareGlobalMaxPool(uint32_t /*steps*/, uint32_t channels) { return OpNeeds{channels, 0, 0}; }
constexpr OpNeeds PrepareFolded(uint32_t steps, uint32_t in, uint32_t out, uint32_t window, uint32_t left) {
  return OpNeeds{out, ValidTaps(steps, window, left) * in * out, 0};
}

}  // namespace trajcast::internal

#endif  // TRAJCAST_RUNTIME_OPS_H_
