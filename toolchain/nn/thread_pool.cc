#include "toolchain/nn/thread_pool.h"

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

namespace trajcast::nn::detail {
namespace {

class ThreadPool {
 public:
  static ThreadPool& Get() {
    static ThreadPool pool;
    return pool;
  }

  // Runs f(c) for every c in [0, chunks) on at most `threads` threads; returns when all are done.
  void Run(int threads, int chunks, const std::function<void(int)>& f) {
    std::unique_lock<std::mutex> exclusive(run_mutex_, std::try_to_lock);
    if (threads <= 1 || chunks <= 1 || chunks > 0xffff || workers_.empty() ||
        !exclusive.owns_lock()) {
      for (int c = 0; c < chunks; ++c) f(c);  // also when another Cnn is using the pool
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      task_ = &f;
      helpers_ = std::min<int>(threads - 1, static_cast<int>(workers_.size()));
      done_.store(0, std::memory_order_relaxed);
      ++generation_;
      next_.store(generation_ << 32 | static_cast<uint64_t>(chunks) << 16,
                  std::memory_order_release);
      published_.store(generation_, std::memory_order_release);
    }
    wake_.notify_all();
    Drain(generation_);
    for (int spin = 0; done_.load(std::memory_order_acquire) < chunks; ++spin) {
      if (spin < kSpins) {
        Pause();
        continue;
      }
      std::unique_lock<std::mutex> lock(mutex_);
      finished_.wait(lock, [&] { return done_.load(std::memory_order_acquire) >= chunks; });
    }
  }

 private:
  static constexpr int kSpins = 4000;  // ~50 us of pause instructions before sleeping

  ThreadPool() {
    const unsigned hw = std::thread::hardware_concurrency();
    for (unsigned i = 1; i < hw; ++i) workers_.emplace_back([this, i] { Work(static_cast<int>(i)); });
  }
  ~ThreadPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : workers_) t.join();
  }

  static void Pause() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }

  // Takes chunks of generation `gen` until none are left. The generation and the chunk count
  // are packed with the next chunk index into one word, so a worker still looking at an older
  // generation can never take a chunk of a later Run: its compare-exchange fails.
  void Drain(uint64_t gen) {
    for (;;) {
      uint64_t v = next_.load(std::memory_order_acquire);
      const auto index = static_cast<int>(v & 0xffff);
      const auto chunks = static_cast<int>((v >> 16) & 0xffff);
      if ((v >> 32) != gen || index >= chunks) return;
      if (!next_.compare_exchange_weak(v, v + 1, std::memory_order_acq_rel)) continue;
      (*task_)(index);
      if (done_.fetch_add(1, std::memory_order_acq_rel) + 1 == chunks) {
        std::lock_guard<std::mutex> lock(mutex_);
        finished_.notify_all();
      }
    }
  }

  void Work(int index) {
    uint64_t seen = 0;
    for (;;) {
      uint64_t gen = published_.load(std::memory_order_acquire);
      for (int spin = 0; gen == seen && spin < kSpins; ++spin) {
        Pause();
        gen = published_.load(std::memory_order_acquire);
      }
      if (gen == seen) {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || published_.load() != seen; });
        if (stop_) return;
        gen = published_.load();
      }
      seen = gen;
      int helpers = 0;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (generation_ != gen) continue;  // already superseded
        helpers = helpers_;
      }
      if (index <= helpers) Drain(gen);
    }
  }

  std::mutex run_mutex_;  // one Run at a time
  std::mutex mutex_;
  std::condition_variable wake_, finished_;
  std::vector<std::thread> workers_;
  const std::function<void(int)>* task_ = nullptr;
  int helpers_ = 0;
  uint64_t generation_ = 0;              // guarded by mutex_
  std::atomic<uint64_t> published_{0};   // generation_, readable without the lock
  std::atomic<uint64_t> next_{0};        // generation << 32 | chunks << 16 | next chunk
  std::atomic<int> done_{0};
  bool stop_ = false;
};

}  // namespace

void RunChunks(int threads, int chunks, const std::function<void(int)>& f) {
  ThreadPool::Get().Run(threads, chunks, f);
}

int ThreadCount(uint32_t requested) {
  if (requested != 0) return static_cast<int>(requested);
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

}  // namespace trajcast::nn::detail
