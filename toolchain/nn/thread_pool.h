// The training code's thread pool, and the parallel loops built on it (internal to trajcast_nn).
//
// A small pool (hardware_concurrency - 1 workers, made on first use) that runs `chunks` pieces of
// work on the caller and the workers, handing out chunks dynamically. Waits spin briefly, then
// sleep. Not OpenMP or Eigen's parallel GEMM: Eigen busy-waits between its threads, and OpenMP
// spins by default, and both then collapse to a fraction of serial speed when other processes
// take a core (measured on the shared 2-core build machine: 4-8x slower than one thread). Here a
// worker that is not scheduled simply gets fewer chunks.
#ifndef TRAJCAST_TOOLCHAIN_NN_THREAD_POOL_H_
#define TRAJCAST_TOOLCHAIN_NN_THREAD_POOL_H_

#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <functional>

namespace trajcast::nn::detail {

using Index = Eigen::Index;

// Runs f(c) for every c in [0, chunks) on at most `threads` threads (the caller and the pool's
// workers); returns when all are done. Runs them all on the caller when threads <= 1, chunks <= 1,
// or another caller holds the pool.
void RunChunks(int threads, int chunks, const std::function<void(int)>& f);

// 0 = std::thread::hardware_concurrency() (at least 1), else `requested`.
int ThreadCount(uint32_t requested);

// Calls f(begin, end) over [0, n) split in pieces of `align` elements, on up to `threads`.
template <typename F>
void ParallelRange(Index n, Index align, int threads, F&& f) {
  const Index pieces = (n + align - 1) / align;
  const int chunks = static_cast<int>(std::min<Index>(pieces, 2 * static_cast<Index>(threads)));
  if (threads <= 1 || chunks <= 1) {
    f(Index{0}, n);
    return;
  }
  const Index per = (pieces + chunks - 1) / chunks * align;
  const std::function<void(int)> task = [&](int c) {
    const Index begin = std::min(n, c * per);
    const Index end = std::min(n, begin + per);
    if (end > begin) f(begin, end);
  };
  RunChunks(threads, chunks, task);
}

// Products below this many multiply-adds run on one thread: handing out work would cost more.
constexpr double kParallelMacs = 1 << 20;

// out = lhs * rhs, the columns of out (and rhs) split into slabs of whole 16-float vectors, each a
// serial Eigen GEMM.
template <typename Lhs, typename Rhs, typename Out>
void Product(const Lhs& lhs, const Rhs& rhs, Out&& out, int threads) {
  const Index n = out.cols();
  const double macs = static_cast<double>(lhs.rows()) * static_cast<double>(lhs.cols()) *
                      static_cast<double>(n);
  if (threads <= 1 || macs < kParallelMacs || n < 64) {
    out.noalias() = lhs * rhs;
    return;
  }
  ParallelRange(n, 16, threads, [&](Index begin, Index end) {
    out.middleCols(begin, end - begin).noalias() = lhs * rhs.middleCols(begin, end - begin);
  });
}

}  // namespace trajcast::nn::detail

#endif  // TRAJCAST_TOOLCHAIN_NN_THREAD_POOL_H_
