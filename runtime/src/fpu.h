// Subnormal floats are flushed to zero for the length of a forecast, and the caller's FPU state is
// restored after it. Without this a model the verifier accepts (every weight finite) can drive its
// activations into the subnormal range, where x86 cores take a microcode assist per operation and
// a forecast gets tens of times slower: data must not stretch the time of a forecast.
//   x86-64: MXCSR.FTZ (results) and MXCSR.DAZ (inputs), for SSE, AVX and AVX-512 alike.
//   AArch64: FPCR.FZ; Armv7E-M with an FPU (Cortex-M7): FPSCR.FZ. Both flush inputs and results.
//   Elsewhere (no FPU, or a compiler without the intrinsics): nothing is changed; such a target's
//   integrator sets flush-to-zero at start-up if the FPU has one (runtime/README.md).
// Cost: one control-register read and two writes per forecast call (tens of cycles).
#ifndef TRAJCAST_RUNTIME_FPU_H_
#define TRAJCAST_RUNTIME_FPU_H_

#include <cstdint>

#if defined(__x86_64__) || defined(__i386__)
#include <xmmintrin.h>
#endif

namespace trajcast::internal {

// The control register that holds flush-to-zero, its flush bits, and how to read and write it.
#if defined(__x86_64__) || defined(__i386__)
using FpuControl = uint32_t;
inline constexpr FpuControl kFlushToZeroBits = 0x8000u | 0x0040u;  // MXCSR.FTZ | MXCSR.DAZ
inline FpuControl ReadFpuControl() { return _mm_getcsr(); }
inline void WriteFpuControl(FpuControl v) { _mm_setcsr(v); }
#elif defined(__aarch64__)
using FpuControl = uint64_t;
inline constexpr FpuControl kFlushToZeroBits = uint64_t{1} << 24;  // FPCR.FZ
inline FpuControl ReadFpuControl() {
  FpuControl v;
  __asm__ __volatile__("mrs %0, fpcr" : "=r"(v));
  return v;
}
inline void WriteFpuControl(FpuControl v) { __asm__ __volatile__("msr fpcr, %0" : : "r"(v) : "memory"); }
#elif defined(__arm__) && defined(__ARM_FP) && !defined(__SOFTFP__)
using FpuControl = uint32_t;
inline constexpr FpuControl kFlushToZeroBits = uint32_t{1} << 24;  // FPSCR.FZ
inline FpuControl ReadFpuControl() {
  FpuControl v;
  __asm__ __volatile__("vmrs %0, fpscr" : "=r"(v));
  return v;
}
inline void WriteFpuControl(FpuControl v) { __asm__ __volatile__("vmsr fpscr, %0" : : "r"(v) : "memory"); }
#else
#define TRAJCAST_NO_FPU_CONTROL 1  // nothing to set: the integrator's start-up code owns the FPU
#endif

class ScopedFlushToZero {
 public:
#ifndef TRAJCAST_NO_FPU_CONTROL
  ScopedFlushToZero() : saved_(ReadFpuControl()) { WriteFpuControl(saved_ | kFlushToZeroBits); }
  ~ScopedFlushToZero() { WriteFpuControl(saved_); }
#else
  ScopedFlushToZero() = default;
#endif
  ScopedFlushToZero(const ScopedFlushToZero&) = delete;
  ScopedFlushToZero& operator=(const ScopedFlushToZero&) = delete;

 private:
#ifndef TRAJCAST_NO_FPU_CONTROL
  FpuControl saved_;
#endif
};

}  // namespace trajcast::internal

#endif  // TRAJCAST_RUNTIME_FPU_H_
