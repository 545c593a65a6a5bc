// Subnormal floats are flushed to zero for the length of a forecast, and the caller's FPU state is
// restored after it. Without this a model the verifier accepts (every weight finite) can drive its
// activations into the subnormal range, where x86 cores take a microcode assist per operation and
// a forecast gets tens of times slower: data must not stretch the time of a forecast.
//   x86-64: MXCSR.FTZ (results) and MXCSR.DAZ (inputs), for SSE, AVX and AVX-512 alike.
//   AArch64: FPCR.FZ; Armv7E-M with an FPU (Cortex-M7): FPSCR.FZ. Both flush inputs and results.
//   Elsewhere (no FPU, or a compiler without the intrinsics): nothing is changed; such a target's
//   integrator sets flush-to-zero at start-up if the FPU has one (runtime/README.md).
// Cost: two control-register reads and two writes per forecast call (tens of cycles).
#ifndef TRAJCAST_RUNTIME_FPU_H_
#define TRAJCAST_RUNTIME_FPU_H_

#include <cstdint>

#if defined(__x86_64__) || defined(__i386__)
#include <xmmintrin.h>
#endif

namespace trajcast::internal {

class ScopedFlushToZero {
 public:
#if defined(__x86_64__) || defined(__i386__)
  static constexpr bool kActive = true;
  ScopedFlushToZero() : saved_(_mm_getcsr()) { _mm_setcsr(saved_ | kFtz | kDaz); }
  ~ScopedFlushToZero() { _mm_setcsr(saved_); }

 private:
  static constexpr uint32_t kFtz = 0x8000u, kDaz = 0x0040u;
  uint32_t saved_;
#elif defined(__aarch64__)
  static constexpr bool kActive = true;
  ScopedFlushToZero() : saved_(Read()) { Write(saved_ | kFz); }
  ~ScopedFlushToZero() { Write(saved_); }

 private:
  static constexpr uint64_t kFz = uint64_t{1} << 24;
  static uint64_t Read() {
    uint64_t v;
    __asm__ __volatile__("mrs %0, fpcr" : "=r"(v));
    return v;
  }
  static void Write(uint64_t v) { __asm__ __volatile__("msr fpcr, %0" : : "r"(v) : "memory"); }
  uint64_t saved_;
#elif defined(__arm__) && defined(__ARM_FP) && !defined(__SOFTFP__)
  static constexpr bool kActive = true;
  ScopedFlushToZero() : saved_(Read()) { Write(saved_ | kFz); }
  ~ScopedFlushToZero() { Write(saved_); }

 private:
  static constexpr uint32_t kFz = uint32_t{1} << 24;
  static uint32_t Read() {
    uint32_t v;
    __asm__ __volatile__("vmrs %0, fpscr" : "=r"(v));
    return v;
  }
  static void Write(uint32_t v) { __asm__ __volatile__("vmsr fpscr, %0" : : "r"(v) : "memory"); }
  uint32_t saved_;
#else
  static constexpr bool kActive = false;
  ScopedFlushToZero() = default;
#endif
  ScopedFlushToZero(const ScopedFlushToZero&) = delete;
  ScopedFlushToZero& operator=(const ScopedFlushToZero&) = delete;
};

}  // namespace trajcast::internal

#endif  // TRAJCAST_RUNTIME_FPU_H_
