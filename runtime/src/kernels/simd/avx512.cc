// AVX-512F kernels (16 floats per vector). The target is set per function with a pragma after the
// includes, so one x86-64 binary carries this set beside the scalar one; Init uses it only when
// the CPU reports AVX-512F (kernels/select.cc).
#include "kernels/simd/simd.h"

#if TRAJCAST_HAVE_AVX512
#include <immintrin.h>

// GCC takes the target for everything below; clang 14 ignores "GCC target" and needs its own form.
#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx512f,fma,f16c"))), apply_to = function)
#else
#pragma GCC push_options
#pragma GCC target("avx512f,fma,f16c")
#endif
// GCC 12's avx512fintrin.h reads its own _mm512_undefined_* placeholders (GCC bug 105593): a false
// "uninitialized" warning from the system header, not from this code.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

namespace trajcast::internal::avx512 {
namespace {

using V = __m512;
constexpr uint32_t kW = 16;
inline V Zero() { return _mm512_setzero_ps(); }
inline V Load(const float* p) { return _mm512_loadu_ps(p); }
inline V LoadHalf(const uint16_t* p) { return _mm512_cvtph_ps(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(p))); }
inline V LoadInt8(const int8_t* p) {
  return _mm512_cvtepi32_ps(_mm512_cvtepi8_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p))));
}
inline V Set1(float x) { return _mm512_set1_ps(x); }
inline V Fma(V a, V b, V c) { return _mm512_fmadd_ps(a, b, c); }
inline V Max(V a, V b) { return _mm512_max_ps(a, b); }
inline V Add(V a, V b) { return _mm512_add_ps(a, b); }
inline void Store(float* p, V v) { _mm512_storeu_ps(p, v); }
inline float HSum(V v) { return _mm512_reduce_add_ps(v); }

#include "kernels/simd/simd_impl.inc"

}  // namespace

const KernelSet& Kernels() {
  static constexpr KernelSet kSet{"avx512", kW, kEntries, sizeof kEntries / sizeof kEntries[0]};
  return kSet;
}

}  // namespace trajcast::internal::avx512

#pragma GCC diagnostic pop
#if defined(__clang__)
#pragma clang attribute pop
#else
#pragma GCC pop_options
#endif
#endif  // TRAJCAST_HAVE_AVX512
