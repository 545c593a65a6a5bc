// The paper's CNN on the Cortex-M7: the folded fp16 model file (issue #9's reduced-precision form)
// linked into flash as const data, a fixed past, and what the build host computed for it. Written
// at build time by the host tool cross/make_paper_m7.cc (paper_m7_data.cc and paper_fp16.tcm);
// the bytes are pulled in by cross/cortex-m7/paper_model.cc with .incbin.
#ifndef TRAJCAST_CROSS_PAPER_M7_H_
#define TRAJCAST_CROSS_PAPER_M7_H_

#include <cstddef>
#include <cstdint>

extern "C" {
extern const uint8_t trajcast_paper_model[];      // the .tcm file, 16-byte aligned, in .rodata
extern const uint8_t trajcast_paper_model_end[];  // one past its last byte
}

namespace trajcast::paper_m7 {

inline constexpr uint32_t kAlpha = 25;
inline constexpr uint32_t kHorizon = 25;
extern const float kPast[2 * kAlpha];             // [alpha][x, y] pixels, oldest first
extern const float kX86Out[2 * kHorizon];         // the runtime's forecast on the build host
extern const double kReference[2 * kHorizon];     // float64 reference of the unfolded fp32 network
extern const uint64_t kX86MultiplyAdds;           // Forecaster::last_work on the build host
extern const char kX86KernelPath[];               // the host's kernel path ("avx512", ...)

// |M7 - x86-64| <= kRelTol * max(1, |x86-64|): the same fp16 weights, summed in another order.
inline constexpr double kRelTol = 1e-4;

}  // namespace trajcast::paper_m7

#endif  // TRAJCAST_CROSS_PAPER_M7_H_
