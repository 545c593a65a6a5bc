// AVX2 + FMA + F16C kernels (8 floats per vector); see avx512.cc for how the target is set.
#include "kernels/simd/simd.h"

#if TRAJCAST_HAVE_AVX2
#include <immintrin.h>

// GCC takes the target for everything below; clang 14 ignores "GCC target" and needs its own form.
#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx2,fma,f16c"))), apply_to = function)
#else
#pragma GCC push_options
#pragma GCC target("avx2,fma,f16c")
#endif

namespace trajcast::internal::avx2 {
namespace {

using V = __m256;
constexpr uint32_t kW = 8;
inline V Zero() { return _mm256_setzero_ps(); }
inline V Load(const float* p) { return _mm256_loadu_ps(p); }
inline V LoadHalf(const uint16_t* p) { return _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p))); }
inline V LoadInt8(const int8_t* p) {
  return _mm256_cvtepi32_ps(_mm256_cvtepi8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p))));
}
inline V Set1(float x) { return _mm256_set1_ps(x); }
inline V Fma(V a, V b, V c) { return _mm256_fmadd_ps(a, b, c); }
inline V Max(V a, V b) { return _mm256_max_ps(a, b); }
inline V Add(V a, V b) { return _mm256_add_ps(a, b); }
inline void Store(float* p, V v) { _mm256_storeu_ps(p, v); }
inline float HSum(V v) {
  const __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  const __m128 h = _mm_add_ps(s, _mm_movehl_ps(s, s));
  return _mm_cvtss_f32(_mm_add_ss(h, _mm_shuffle_ps(h, h, 1)));
}

#include "kernels/simd/simd_impl.inc"

}  // namespace

const KernelSet& Kernels() {
  static constexpr KernelSet kSet{"avx2", kW, kEntries, sizeof kEntries / sizeof kEntries[0]};
  return kSet;
}

}  // namespace trajcast::internal::avx2

#if defined(__clang__)
#pragma clang attribute pop
#else
#pragma GCC pop_options
#endif
#endif  // TRAJCAST_HAVE_AVX2
