// NEON kernels for aarch64 (4 floats per vector; NEON and fp16 conversion are baseline there).
#include "kernels/simd/simd.h"

#if TRAJCAST_HAVE_NEON
#include <arm_neon.h>

namespace trajcast::internal::neon {
namespace {

using V = float32x4_t;
constexpr uint32_t kW = 4;
inline V Zero() { return vdupq_n_f32(0.0f); }
inline V Load(const float* p) { return vld1q_f32(p); }
inline V LoadHalf(const uint16_t* p) { return vcvt_f32_f16(vreinterpret_f16_u16(vld1_u16(p))); }
inline V LoadInt8(const int8_t* p) {  // 4 bytes -> 4 floats
  int32_t bytes;
  __builtin_memcpy(&bytes, p, sizeof bytes);
  const int16x8_t h = vmovl_s8(vreinterpret_s8_s32(vdup_n_s32(bytes)));
  return vcvtq_f32_s32(vmovl_s16(vget_low_s16(h)));
}
inline V Set1(float x) { return vdupq_n_f32(x); }
inline V Fma(V a, V b, V c) { return vfmaq_f32(c, a, b); }
inline V Max(V a, V b) { return vmaxq_f32(a, b); }
inline V Add(V a, V b) { return vaddq_f32(a, b); }
inline void Store(float* p, V v) { vst1q_f32(p, v); }
inline float HSum(V v) { return vaddvq_f32(v); }

#include "kernels/simd/simd_impl.inc"

}  // namespace

const KernelSet& Kernels() {
  static constexpr KernelSet kSet{"neon", kW, kEntries, sizeof kEntries / sizeof kEntries[0]};
  return kSet;
}

}  // namespace trajcast::internal::neon
#endif  // TRAJCAST_HAVE_NEON
