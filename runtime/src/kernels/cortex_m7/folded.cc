// long: the int8 kernels are spelled-out assembly, one straight-line body per loop remainder (the
// edge forms and the interior groups), so that no block or pair tests a count at run time.
#include <cfloat>
#include <cmath>

#include "kernels/cortex_m7/asm_common.h"
#include "kernels/cortex_m7/cortex_m7.h"
#include "kernels/reference/reference.h"
#include "trajcast/forecaster.h"  // kMaxAlpha

// The folded op (kernels.h FoldedParams) on the Cortex-M7. Every kernel keeps the running maximum
// over positions in the output row (initialised to -FLT_MAX, so the first position's value wins,
// as in the scalar kernel) and walks the positions inside each block of output channels.
namespace trajcast::internal::cortex_m7 {
namespace {

constexpr uint32_t kMaxWindowInputs = kMaxAlpha * 4;  // steps x input channels (2, or 4 with boxes)

int32_t FirstTap(int32_t t, int32_t left) { return left - t > 0 ? left - t : 0; }
int32_t EndTap(int32_t t, int32_t steps, int32_t window, int32_t left) {
  return steps - t + left < window ? steps - t + left : window;
}

void FillLowest(float* y, size_t n) {
  for (size_t c = 0; c < n; ++c) y[c] = -FLT_MAX;
}

// ---- fp32 / fp16, kBlocked16: 16 accumulators s0-s15 (from the bias), one input broadcast per
// row (s24), the row's 16 weights by VLDM; then y = max(y, acc) by VMAXNM.

// rows >= 1; w: 16 floats per row; x: one float per row.
inline void Block16F32(const float* bias, const float* w, const float* x, uint32_t rows, float* y) {
  asm volatile(
      "vldm %[bias], {s0-s15}\n\t"
      TRAJCAST_M7_BLOCK16_ROWS_LOOP
      "vldm %[y], {s16-s31}\n\t"
      "vmaxnm.f32 s0, s0, s16\n\t"
      "vmaxnm.f32 s1, s1, s17\n\t"
      "vmaxnm.f32 s2, s2, s18\n\t"
      "vmaxnm.f32 s3, s3, s19\n\t"
      "vmaxnm.f32 s4, s4, s20\n\t"
      "vmaxnm.f32 s5, s5, s21\n\t"
      "vmaxnm.f32 s6, s6, s22\n\t"
      "vmaxnm.f32 s7, s7, s23\n\t"
      "vmaxnm.f32 s8, s8, s24\n\t"
      "vmaxnm.f32 s9, s9, s25\n\t"
      "vmaxnm.f32 s10, s10, s26\n\t"
      "vmaxnm.f32 s11, s11, s27\n\t"
      "vmaxnm.f32 s12, s12, s28\n\t"
      "vmaxnm.f32 s13, s13, s29\n\t"
      "vmaxnm.f32 s14, s14, s30\n\t"
      "vmaxnm.f32 s15, s15, s31\n\t"
      "vstm %[y], {s0-s15}\n\t"
      : [w] "+r"(w), [x] "+r"(x), [rows] "+r"(rows)
      : [bias] "r"(bias), [y] "r"(y)
      : "s0", "s1", "s2", "s3", "s4", "s5", "s6", "s7", "s8", "s9", "s10", "s11", "s12", "s13", "s14", "s15", "s16", "s17", "s18", "s19", "s20", "s21", "s22", "s23", "s24", "s25", "s26", "s27", "s28", "s29", "s30", "s31", "cc", "memory");
}

// The same over binary16 weights: 8 words per row, each converted by VCVTB (low half, channel
// 2m) and VCVTT (high half, channel 2m + 1).
inline void Block16F16(const float* bias, const uint16_t* w, const float* x, uint32_t rows, float* y) {
  asm volatile(
      "vldm %[bias], {s0-s15}\n\t"
      "1:\n\t"
      "vldmia %[x]!, {s24}\n\t"
      "vldmia %[w]!, {s16-s23}\n\t"
      "vcvtb.f32.f16 s25, s16\n\t"
      "vcvtt.f32.f16 s26, s16\n\t"
      "vfma.f32 s0, s25, s24\n\t"
      "vfma.f32 s1, s26, s24\n\t"
      "vcvtb.f32.f16 s27, s17\n\t"
      "vcvtt.f32.f16 s28, s17\n\t"
      "vfma.f32 s2, s27, s24\n\t"
      "vfma.f32 s3, s28, s24\n\t"
      "vcvtb.f32.f16 s25, s18\n\t"
      "vcvtt.f32.f16 s26, s18\n\t"
      "vfma.f32 s4, s25, s24\n\t"
      "vfma.f32 s5, s26, s24\n\t"
      "vcvtb.f32.f16 s27, s19\n\t"
      "vcvtt.f32.f16 s28, s19\n\t"
      "vfma.f32 s6, s27, s24\n\t"
      "vfma.f32 s7, s28, s24\n\t"
      "vcvtb.f32.f16 s25, s20\n\t"
      "vcvtt.f32.f16 s26, s20\n\t"
      "vfma.f32 s8, s25, s24\n\t"
      "vfma.f32 s9, s26, s24\n\t"
      "vcvtb.f32.f16 s27, s21\n\t"
      "vcvtt.f32.f16 s28, s21\n\t"
      "vfma.f32 s10, s27, s24\n\t"
      "vfma.f32 s11, s28, s24\n\t"
      "vcvtb.f32.f16 s25, s22\n\t"
      "vcvtt.f32.f16 s26, s22\n\t"
      "vfma.f32 s12, s25, s24\n\t"
      "vfma.f32 s13, s26, s24\n\t"
      "vcvtb.f32.f16 s27, s23\n\t"
      "vcvtt.f32.f16 s28, s23\n\t"
      "vfma.f32 s14, s27, s24\n\t"
      "vfma.f32 s15, s28, s24\n\t"
      "subs %[rows], %[rows], #1\n\t"
      "bne 1b\n\t"
      "vldm %[y], {s16-s31}\n\t"
      "vmaxnm.f32 s0, s0, s16\n\t"
      "vmaxnm.f32 s1, s1, s17\n\t"
      "vmaxnm.f32 s2, s2, s18\n\t"
      "vmaxnm.f32 s3, s3, s19\n\t"
      "vmaxnm.f32 s4, s4, s20\n\t"
      "vmaxnm.f32 s5, s5, s21\n\t"
      "vmaxnm.f32 s6, s6, s22\n\t"
      "vmaxnm.f32 s7, s7, s23\n\t"
      "vmaxnm.f32 s8, s8, s24\n\t"
      "vmaxnm.f32 s9, s9, s25\n\t"
      "vmaxnm.f32 s10, s10, s26\n\t"
      "vmaxnm.f32 s11, s11, s27\n\t"
      "vmaxnm.f32 s12, s12, s28\n\t"
      "vmaxnm.f32 s13, s13, s29\n\t"
      "vmaxnm.f32 s14, s14, s30\n\t"
      "vmaxnm.f32 s15, s15, s31\n\t"
      "vstm %[y], {s0-s15}\n\t"
      : [w] "+r"(w), [x] "+r"(x), [rows] "+r"(rows)
      : [bias] "r"(bias), [y] "r"(y)
      : "s0", "s1", "s2", "s3", "s4", "s5", "s6", "s7", "s8", "s9", "s10", "s11", "s12", "s13", "s14", "s15", "s16", "s17", "s18", "s19", "s20", "s21", "s22", "s23", "s24", "s25", "s26", "s27", "s28", "s29", "s30", "s31", "cc", "memory");
}

template <typename W>
void FoldedBlocked(const FoldedParams& p, const W* weights, uint32_t batch, const float* input, size_t in_stride,
                   float* output, size_t out_stride) {
  const auto steps = static_cast<int32_t>(p.steps), window = static_cast<int32_t>(p.window), left = static_cast<int32_t>(p.window_left);
  const size_t cin = p.in_channels, channels = p.out_channels;
  const size_t block = FoldedStoredRows(p) * kLayoutBlock;
  for (uint32_t b = 0; b < batch; ++b) {
    const float* x = input + b * in_stride;
    float* y = output + b * out_stride;
    FillLowest(y, channels);
    for (size_t c0 = 0; c0 < channels; c0 += kLayoutBlock) {
      const W* wb = weights + (c0 / kLayoutBlock) * block;
      for (int32_t t = 0; t < steps; ++t) {
        const size_t k = p.kernel_of_step[t];
        const int32_t d0 = FirstTap(t, left), d1 = EndTap(t, steps, window, left);
        const auto rows = static_cast<uint32_t>(static_cast<size_t>(d1 - d0) * cin);
        const W* w = wb + FoldedRow(p, k, static_cast<size_t>(d0)) * kLayoutBlock;
        const float* xr = x + static_cast<size_t>(t - left + d0) * cin;
        if constexpr (sizeof(W) == 4) {
          Block16F32(p.bias + k * channels + c0, w, xr, rows, y + c0);
        } else {
          Block16F16(p.bias + k * channels + c0, w, xr, rows, y + c0);
        }
      }
    }
  }
}

// ---- int8, kTapPairs4. The window is quantised once per vehicle to int16 (x = q * sx, one sx per
// window) so SMLAD pairs two rows' weights with two rows' inputs: rows 2p and 2p + 1 of a position
// are one 32-bit word of the int16 window (Cin even). The integer sums are exact: |q_w| <= 127,
// |q_x| <= 32767 and at most 512 rows (window x Cin; a longer window runs the scalar kernel) stay
// below 2^31. Each position's value is bias + scale * sx * sum, as the scalar kernel's
// bias + scale * sum over the float inputs; quantising the input adds at most sx / 2 per input.

// x[i] ~ q[i] * scale: round to nearest (VCVTA), |q| <= 32767; returns the scale (0 for a zero window).
float QuantiseWindow(const float* x, size_t n, int16_t* q) {
  float amax = 0.0f;
  for (size_t i = 0; i < n; ++i) amax = std::fmax(amax, std::fabs(x[i]));
  if (!(amax > 0.0f)) {
    for (size_t i = 0; i < n; ++i) q[i] = 0;
    return 0.0f;
  }
  const float inv = 32767.0f / amax;
  for (size_t i = 0; i < n; ++i) {
    const int32_t r = RoundNearest(x[i] * inv);
    q[i] = static_cast<int16_t>(r > 32767 ? 32767 : (r < -32767 ? -32767 : r));
  }
  return amax / 32767.0f;
}

// One position, every 4-channel block (laid out in the order the asm reads it):
struct EdgeState {
  const float* scale;      // [C] of the position's kernel, advanced by 4 per block
  const float* bias;       // [C], likewise
  float* y;                // [C] running maximum, likewise
  uint32_t w_gap;          // bytes from the end of a block's pairs to the next block's first
  const float* bias_end;   // bias + C
  const int16_t* x;        // the position's first input pair
  uint32_t loops;          // (pairs - 1) / 4: the four-pair loop's count
  uint32_t unused;         // the asm's slot for where the previous block's maxima go
};

// w: the first pair of block 0 (8 bytes per pair: channels (0, 1) then (2, 3)); s0 = sx.
// Per block: SMUAD on the first pair, SMLAD on the rest ((pairs - 1) % 4 of them first, then four
// pairs per loop), then y = max(y, bias + (scale * sx) * float(sum)) for its 4 channels. One
// function per ((pairs - 1) % 4, loops > 0), chosen by the caller, so no block tests either.
// The float step of a block runs during the next block's first pairs, one FPU instruction beside
// each SXTB16 / SMUAD / SMLAD (the M7 issues an integer DSP instruction and an FPU one in the same
// cycle; run alone, the 16 were 16 of the 32 cycles of a block's tail in cross/qemu_insn_count.c's
// cost table): a block ends by loading its
// scales, biases and maxima into s4-s11 and s16-s19 and its sums into s0-s3, and the next block
// finishes them and stores the maxima where the previous one read them ([sp, #28]; before the
// first block a 16-byte dummy on the stack). After the last block the step runs alone.
#define TRAJCAST_M7_SMUAD(acc, w, x) "smuad " #acc ", " #w ", " #x "\n\t"
#define TRAJCAST_M7_SMLAD(acc, w, x) "smlad " #acc ", " #w ", " #x ", " #acc "\n\t"
// One tap pair: two weight words (r8, r9: channels 0-1 and 2-3 of both rows), one input word (r3),
// each word's SXTB16 pair and two multiply-adds; a..h: the other stream's instructions ("" none).
#define TRAJCAST_M7_EDGE_PAIR(mac, a, b, c, d, e, f, g, h)                                              \
  "ldrd r8, r9, [r0], #8\n\t"                                                                       \
  "ldr r3, [r1], #4\n\t"                                                                            \
  "sxtb16 r12, r8, ror #8\n\t" a "sxtb16 r8, r8\n\t" b mac(r4, r8, r3) c mac(r5, r12, r3) d            \
  "sxtb16 r12, r9, ror #8\n\t" e "sxtb16 r9, r9\n\t" f mac(r6, r9, r3) g mac(r7, r12, r3) h
// Two tap pairs from one LDM of four weight words and one LDRD of two input words (r3, lr).
#define TRAJCAST_M7_EDGE_TWO_PAIRS(a, b, c, d, e, f, g, h)                                             \
  "ldm r0!, {r8-r11}\n\t"                                                                           \
  "ldrd r3, lr, [r1], #8\n\t"                                                                       \
  "sxtb16 r12, r8, ror #8\n\t" a "sxtb16 r8, r8\n\t" b TRAJCAST_M7_SMLAD(r4, r8, r3) c                  \
  TRAJCAST_M7_SMLAD(r5, r12, r3) d "sxtb16 r12, r9, ror #8\n\t" e "sxtb16 r9, r9\n\t" f                \
  TRAJCAST_M7_SMLAD(r6, r9, r3) g TRAJCAST_M7_SMLAD(r7, r12, r3) h                                     \
  "sxtb16 r12, r10, ror #8\n\t"                                                                     \
  "sxtb16 r10, r10\n\t" TRAJCAST_M7_SMLAD(r4, r10, lr) TRAJCAST_M7_SMLAD(r5, r12, lr)                  \
  "sxtb16 r12, r11, ror #8\n\t"                                                                     \
  "sxtb16 r11, r11\n\t" TRAJCAST_M7_SMLAD(r6, r11, lr) TRAJCAST_M7_SMLAD(r7, r12, lr)
// The previous block's float step: sums to float, scale x sx, + bias, max with its maxima.
#define TRAJCAST_M7_F_CVT "vcvt.f32.s32 s0, s0\n\t", "vcvt.f32.s32 s1, s1\n\t", "vcvt.f32.s32 s2, s2\n\t", "vcvt.f32.s32 s3, s3\n\t"
#define TRAJCAST_M7_F_MUL "vmul.f32 s4, s4, s15\n\t", "vmul.f32 s5, s5, s15\n\t", "vmul.f32 s6, s6, s15\n\t", "vmul.f32 s7, s7, s15\n\t"
#define TRAJCAST_M7_F_FMA "vfma.f32 s8, s4, s0\n\t", "vfma.f32 s9, s5, s1\n\t", "vfma.f32 s10, s6, s2\n\t", "vfma.f32 s11, s7, s3\n\t"
#define TRAJCAST_M7_F_MAX "vmaxnm.f32 s16, s16, s8\n\t", "vmaxnm.f32 s17, s17, s9\n\t", "vmaxnm.f32 s18, s18, s10\n\t", "vmaxnm.f32 s19, s19, s11\n\t"
#define TRAJCAST_M7_NONE "", "", "", ""
#define TRAJCAST_M7_CAT4(a, b, c, d) a b c d
#define TRAJCAST_M7_EXPAND(m, ...) m(__VA_ARGS__)
#define TRAJCAST_M7_FIRST_PAIR TRAJCAST_M7_EXPAND(TRAJCAST_M7_EDGE_PAIR, TRAJCAST_M7_SMUAD, TRAJCAST_M7_F_CVT, TRAJCAST_M7_F_MUL)
#define TRAJCAST_M7_FP_REST TRAJCAST_M7_EXPAND(TRAJCAST_M7_CAT4, TRAJCAST_M7_F_FMA) TRAJCAST_M7_EXPAND(TRAJCAST_M7_CAT4, TRAJCAST_M7_F_MAX)
#define TRAJCAST_M7_PAIR_FP_REST TRAJCAST_M7_EXPAND(TRAJCAST_M7_EDGE_PAIR, TRAJCAST_M7_SMLAD, TRAJCAST_M7_F_FMA, TRAJCAST_M7_F_MAX)
#define TRAJCAST_M7_PAIR TRAJCAST_M7_EXPAND(TRAJCAST_M7_EDGE_PAIR, TRAJCAST_M7_SMLAD, TRAJCAST_M7_NONE, TRAJCAST_M7_NONE)
#define TRAJCAST_M7_TWO_PAIRS_FP_REST TRAJCAST_M7_EXPAND(TRAJCAST_M7_EDGE_TWO_PAIRS, TRAJCAST_M7_F_FMA, TRAJCAST_M7_F_MAX)
#define TRAJCAST_M7_TWO_PAIRS TRAJCAST_M7_EXPAND(TRAJCAST_M7_EDGE_TWO_PAIRS, TRAJCAST_M7_NONE, TRAJCAST_M7_NONE)
#define TRAJCAST_M7_EDGE_HEAD         \
  "push {r4-r11, lr}\n\t"             \
  "vpush {s16-s19}\n\t"               \
  "sub sp, sp, #48\n\t"               \
  "ldm r1, {r2-r9}\n\t"               \
  "stm sp, {r2-r9}\n\t"               \
  "add r2, sp, #32\n\t"               \
  "str r2, [sp, #28]\n\t"             \
  "vmov.f32 s15, s0\n\t"              \
  "1:\n\t"                            \
  "ldr r1, [sp, #20]\n\t"
#define TRAJCAST_M7_STORE_PREVIOUS "ldr lr, [sp, #28]\n\t" "vstm lr, {s16-s19}\n\t"
#define TRAJCAST_M7_EDGE_LOOP "ldr r2, [sp, #24]\n\t" "3:\n\t" TRAJCAST_M7_TWO_PAIRS TRAJCAST_M7_TWO_PAIRS "subs r2, r2, #1\n\t" "bne 3b\n\t"
// The block's sums, scales, biases and maxima into the FPU, where its maxima go, the next block.
#define TRAJCAST_M7_EDGE_BLOCK_END      \
  "vmov s0, s1, r4, r5\n\t"             \
  "ldm sp, {r3, r8, r9, r10, r11}\n\t"  \
  "vmov s2, s3, r6, r7\n\t"             \
  "add r0, r0, r10\n\t"                 \
  "vldmia r3!, {s4-s7}\n\t"             \
  "vldmia r8!, {s8-s11}\n\t"            \
  "str r9, [sp, #28]\n\t"               \
  "vldmia r9!, {s16-s19}\n\t"           \
  "cmp r8, r11\n\t"                     \
  "stm sp, {r3, r8, r9}\n\t"            \
  "bne 1b\n\t"
#define TRAJCAST_M7_EDGE_TAIL                                                                          \
  TRAJCAST_M7_EXPAND(TRAJCAST_M7_CAT4, TRAJCAST_M7_F_CVT) TRAJCAST_M7_EXPAND(TRAJCAST_M7_CAT4, TRAJCAST_M7_F_MUL) \
  TRAJCAST_M7_FP_REST TRAJCAST_M7_STORE_PREVIOUS                                                       \
  "add sp, sp, #48\n\t"                                                                             \
  "vpop {s16-s19}\n\t"                                                                              \
  "pop {r4-r11, pc}\n\t"
#define TRAJCAST_EDGE_I8(name, pairs, loop)                                                             \
  __attribute__((naked, noinline)) void name(const int8_t* /*w*/, const EdgeState* /*st*/, float /*sx*/) { \
    asm(TRAJCAST_M7_EDGE_HEAD pairs TRAJCAST_M7_STORE_PREVIOUS loop TRAJCAST_M7_EDGE_BLOCK_END              \
            TRAJCAST_M7_EDGE_TAIL);                                                                      \
  }
TRAJCAST_EDGE_I8(EdgeI8R0L0, TRAJCAST_M7_FIRST_PAIR TRAJCAST_M7_FP_REST, "")
TRAJCAST_EDGE_I8(EdgeI8R0L1, TRAJCAST_M7_FIRST_PAIR TRAJCAST_M7_FP_REST, TRAJCAST_M7_EDGE_LOOP)
TRAJCAST_EDGE_I8(EdgeI8R1L0, TRAJCAST_M7_FIRST_PAIR TRAJCAST_M7_PAIR_FP_REST, "")
TRAJCAST_EDGE_I8(EdgeI8R1L1, TRAJCAST_M7_FIRST_PAIR TRAJCAST_M7_PAIR_FP_REST, TRAJCAST_M7_EDGE_LOOP)
TRAJCAST_EDGE_I8(EdgeI8R2L0, TRAJCAST_M7_FIRST_PAIR TRAJCAST_M7_TWO_PAIRS_FP_REST, "")
TRAJCAST_EDGE_I8(EdgeI8R2L1, TRAJCAST_M7_FIRST_PAIR TRAJCAST_M7_TWO_PAIRS_FP_REST, TRAJCAST_M7_EDGE_LOOP)
TRAJCAST_EDGE_I8(EdgeI8R3L0, TRAJCAST_M7_FIRST_PAIR TRAJCAST_M7_TWO_PAIRS_FP_REST TRAJCAST_M7_PAIR, "")
TRAJCAST_EDGE_I8(EdgeI8R3L1, TRAJCAST_M7_FIRST_PAIR TRAJCAST_M7_TWO_PAIRS_FP_REST TRAJCAST_M7_PAIR, TRAJCAST_M7_EDGE_LOOP)
#undef TRAJCAST_EDGE_I8

using EdgeFn = void (*)(const int8_t*, const EdgeState*, float);
EdgeFn EdgeFor(uint32_t pairs) {
  static constexpr EdgeFn kFns[4][2] = {{&EdgeI8R0L0, &EdgeI8R0L1},
                                        {&EdgeI8R1L0, &EdgeI8R1L1},
                                        {&EdgeI8R2L0, &EdgeI8R2L1},
                                        {&EdgeI8R3L0, &EdgeI8R3L1}};
  return kFns[(pairs - 1) % 4][(pairs - 1) / 4 > 0 ? 1 : 0];
}

// The positions of an interior run (sharing one kernel; Cin 2, so position j's input pair p is the
// window's word p + j) in groups of three and a last group of two, one channel pair; returns the
// largest integer sum over the run of channel c (r0) and c + 1 (r1). Per pair one weight word (two SXTB16),
// one further input word (the others slide over from the pairs before: registers in rotation, the
// loop unrolled by the group size) and two SMLAD per position: 10 instructions for 12
// multiply-adds with three positions. The next pair's loads sit right after the last use of
// their registers, behind an SMLAD, where the M7 can issue both in one cycle.
struct InteriorState {
  const int16_t* const* xs;  // [triples] the first input word of each group of three
  uint32_t triples;          // may be 0
  uint32_t loops3;           // (pairs - 2) / 3: between the first pair and the last
  uint32_t rest3;            // (pairs - 2) % 3
  const int16_t* pair_x;     // the first input word of a last group of two, or null
  uint32_t loops2;           // (pairs - 2) / 2
  uint32_t rest2;            // (pairs - 2) % 2
};

// w: the channel pair's word of the first pair (stride 8 bytes per pair); pairs >= 2.
// long: the groups of three and the group of two with every remainder, in straight-line assembly
__attribute__((naked, noinline)) uint64_t InteriorI8(const int8_t* /*w*/, const InteriorState* /*st*/) {
  asm("push {r4-r11, lr}\n\t"
      "sub sp, sp, #40\n\t"
      "ldm r1, {r2-r8}\n\t"
      "stm sp, {r2-r8}\n\t"
      "mov r2, #0x80000000\n\t"
      "mov r3, r2\n\t"
      "strd r2, r3, [sp, #28]\n\t"
      "str r0, [sp, #36]\n\t"
      "ldr r2, [sp, #4]\n\t"
      "cmp r2, #0\n\t"
      "beq 7f\n\t"
      "1:\n\t"
      "ldr r1, [sp]\n\t"
      "ldr r2, [r1], #4\n\t"
      "str r1, [sp]\n\t"
      "ldr r0, [sp, #36]\n\t"
      "ldm r2!, {r11, r12, lr}\n\t"
      "mov r1, r2\n\t"
      "ldr r9, [r0], #8\n\t"
      "sxtb16 r10, r9, ror #8\n\t"
      "sxtb16 r9, r9\n\t"
      "smuad r3, r9, r11\n\t"
      "smuad r4, r10, r11\n\t"
      "ldr r11, [r1], #4\n\t"
      "smuad r5, r9, r12\n\t"
      "smuad r6, r10, r12\n\t"
      "smuad r7, r9, lr\n\t"
      "ldr r9, [r0], #8\n\t"
      "smuad r8, r10, lr\n\t"
      "sxtb16 r10, r9, ror #8\n\t"
      "sxtb16 r9, r9\n\t"
      "ldr r2, [sp, #8]\n\t"
      "cmp r2, #0\n\t"
      "beq 13f\n\t"
      "12:\n\t"
      "smlad r3, r9, r12, r3\n\t"
      "smlad r4, r10, r12, r4\n\t"
      "ldr r12, [r1], #4\n\t"
      "smlad r5, r9, lr, r5\n\t"
      "smlad r6, r10, lr, r6\n\t"
      "smlad r7, r9, r11, r7\n\t"
      "ldr r9, [r0], #8\n\t"
      "smlad r8, r10, r11, r8\n\t"
      "sxtb16 r10, r9, ror #8\n\t"
      "sxtb16 r9, r9\n\t"
      "smlad r3, r9, lr, r3\n\t"
      "smlad r4, r10, lr, r4\n\t"
      "ldr lr, [r1], #4\n\t"
      "smlad r5, r9, r11, r5\n\t"
      "smlad r6, r10, r11, r6\n\t"
      "smlad r7, r9, r12, r7\n\t"
      "ldr r9, [r0], #8\n\t"
      "smlad r8, r10, r12, r8\n\t"
      "sxtb16 r10, r9, ror #8\n\t"
      "sxtb16 r9, r9\n\t"
      "smlad r3, r9, r11, r3\n\t"
      "smlad r4, r10, r11, r4\n\t"
      "ldr r11, [r1], #4\n\t"
      "smlad r5, r9, r12, r5\n\t"
      "smlad r6, r10, r12, r6\n\t"
      "smlad r7, r9, lr, r7\n\t"
      "ldr r9, [r0], #8\n\t"
      "smlad r8, r10, lr, r8\n\t"
      "sxtb16 r10, r9, ror #8\n\t"
      "sxtb16 r9, r9\n\t"
      "subs r2, r2, #1\n\t"
      "bne 12b\n\t"
      "13:\n\t"
      "ldr r2, [sp, #12]\n\t"
      "cmp r2, #1\n\t"
      "beq 16f\n\t"
      "cmp r2, #2\n\t"
      "beq 17f\n\t"
      "smlad r3, r9, r12, r3\n\t"
      "smlad r4, r10, r12, r4\n\t"
      "smlad r5, r9, lr, r5\n\t"
      "smlad r6, r10, lr, r6\n\t"
      "smlad r7, r9, r11, r7\n\t"
      "smlad r8, r10, r11, r8\n\t"
      "b 14f\n\t"
      "16:\n\t"
      "smlad r3, r9, r12, r3\n\t"
      "smlad r4, r10, r12, r4\n\t"
      "ldr r12, [r1], #4\n\t"
      "smlad r5, r9, lr, r5\n\t"
      "smlad r6, r10, lr, r6\n\t"
      "smlad r7, r9, r11, r7\n\t"
      "ldr r9, [r0], #8\n\t"
      "smlad r8, r10, r11, r8\n\t"
      "sxtb16 r10, r9, ror #8\n\t"
      "sxtb16 r9, r9\n\t"
      "smlad r3, r9, lr, r3\n\t"
      "smlad r4, r10, lr, r4\n\t"
      "smlad r5, r9, r11, r5\n\t"
      "smlad r6, r10, r11, r6\n\t"
      "smlad r7, r9, r12, r7\n\t"
      "smlad r8, r10, r12, r8\n\t"
      "b 14f\n\t"
      "17:\n\t"
      "smlad r3, r9, r12, r3\n\t"
      "smlad r4, r10, r12, r4\n\t"
      "ldr r12, [r1], #4\n\t"
      "smlad r5, r9, lr, r5\n\t"
      "smlad r6, r10, lr, r6\n\t"
      "smlad r7, r9, r11, r7\n\t"
      "ldr r9, [r0], #8\n\t"
      "smlad r8, r10, r11, r8\n\t"
      "sxtb16 r10, r9, ror #8\n\t"
      "sxtb16 r9, r9\n\t"
      "smlad r3, r9, lr, r3\n\t"
      "smlad r4, r10, lr, r4\n\t"
      "ldr lr, [r1], #4\n\t"
      "smlad r5, r9, r11, r5\n\t"
      "smlad r6, r10, r11, r6\n\t"
      "smlad r7, r9, r12, r7\n\t"
      "ldr r9, [r0], #8\n\t"
      "smlad r8, r10, r12, r8\n\t"
      "sxtb16 r10, r9, ror #8\n\t"
      "sxtb16 r9, r9\n\t"
      "smlad r3, r9, r11, r3\n\t"
      "smlad r4, r10, r11, r4\n\t"
      "smlad r5, r9, r12, r5\n\t"
      "smlad r6, r10, r12, r6\n\t"
      "smlad r7, r9, lr, r7\n\t"
      "smlad r8, r10, lr, r8\n\t"
      "14:\n\t"
      "ldrd r0, r1, [sp, #28]\n\t"
      "cmp r0, r3\n\t"
      "it lt\n\t"
      "movlt r0, r3\n\t"
      "cmp r0, r5\n\t"
      "it lt\n\t"
      "movlt r0, r5\n\t"
      "cmp r0, r7\n\t"
      "it lt\n\t"
      "movlt r0, r7\n\t"
      "cmp r1, r4\n\t"
      "it lt\n\t"
      "movlt r1, r4\n\t"
      "cmp r1, r6\n\t"
      "it lt\n\t"
      "movlt r1, r6\n\t"
      "cmp r1, r8\n\t"
      "it lt\n\t"
      "movlt r1, r8\n\t"
      "strd r0, r1, [sp, #28]\n\t"
      "ldr r2, [sp, #4]\n\t"
      "subs r2, r2, #1\n\t"
      "str r2, [sp, #4]\n\t"
      "bne 1b\n\t"
      "7:\n\t"
      "ldr r2, [sp, #16]\n\t"
      "cmp r2, #0\n\t"
      "beq 8f\n\t"
      "ldr r0, [sp, #36]\n\t"
      "ldm r2!, {r11, r12}\n\t"
      "mov r1, r2\n\t"
      "ldr r9, [r0], #8\n\t"
      "sxtb16 r10, r9, ror #8\n\t"
      "sxtb16 r9, r9\n\t"
      "smuad r3, r9, r11\n\t"
      "smuad r4, r10, r11\n\t"
      "ldr r11, [r1], #4\n\t"
      "smuad r5, r9, r12\n\t"
      "ldr r9, [r0], #8\n\t"
      "smuad r6, r10, r12\n\t"
      "sxtb16 r10, r9, ror #8\n\t"
      "sxtb16 r9, r9\n\t"
      "ldr r2, [sp, #20]\n\t"
      "cmp r2, #0\n\t"
      "beq 23f\n\t"
      "22:\n\t"
      "smlad r3, r9, r12, r3\n\t"
      "smlad r4, r10, r12, r4\n\t"
      "ldr r12, [r1], #4\n\t"
      "smlad r5, r9, r11, r5\n\t"
      "ldr r9, [r0], #8\n\t"
      "smlad r6, r10, r11, r6\n\t"
      "sxtb16 r10, r9, ror #8\n\t"
      "sxtb16 r9, r9\n\t"
      "smlad r3, r9, r11, r3\n\t"
      "smlad r4, r10, r11, r4\n\t"
      "ldr r11, [r1], #4\n\t"
      "smlad r5, r9, r12, r5\n\t"
      "ldr r9, [r0], #8\n\t"
      "smlad r6, r10, r12, r6\n\t"
      "sxtb16 r10, r9, ror #8\n\t"
      "sxtb16 r9, r9\n\t"
      "subs r2, r2, #1\n\t"
      "bne 22b\n\t"
      "23:\n\t"
      "ldr r2, [sp, #24]\n\t"
      "cmp r2, #1\n\t"
      "beq 26f\n\t"
      "smlad r3, r9, r12, r3\n\t"
      "smlad r4, r10, r12, r4\n\t"
      "smlad r5, r9, r11, r5\n\t"
      "smlad r6, r10, r11, r6\n\t"
      "b 24f\n\t"
      "26:\n\t"
      "smlad r3, r9, r12, r3\n\t"
      "smlad r4, r10, r12, r4\n\t"
      "ldr r12, [r1], #4\n\t"
      "smlad r5, r9, r11, r5\n\t"
      "ldr r9, [r0], #8\n\t"
      "smlad r6, r10, r11, r6\n\t"
      "sxtb16 r10, r9, ror #8\n\t"
      "sxtb16 r9, r9\n\t"
      "smlad r3, r9, r11, r3\n\t"
      "smlad r4, r10, r11, r4\n\t"
      "smlad r5, r9, r12, r5\n\t"
      "smlad r6, r10, r12, r6\n\t"
      "24:\n\t"
      "ldrd r0, r1, [sp, #28]\n\t"
      "cmp r0, r3\n\t"
      "it lt\n\t"
      "movlt r0, r3\n\t"
      "cmp r0, r5\n\t"
      "it lt\n\t"
      "movlt r0, r5\n\t"
      "cmp r1, r4\n\t"
      "it lt\n\t"
      "movlt r1, r4\n\t"
      "cmp r1, r6\n\t"
      "it lt\n\t"
      "movlt r1, r6\n\t"
      "strd r0, r1, [sp, #28]\n\t"
      "8:\n\t"
      "ldrd r0, r1, [sp, #28]\n\t"
      "add sp, sp, #40\n\t"
      "pop {r4-r11, pc}\n\t");
}

}  // namespace

void FoldedF32Blocked(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
                      size_t out_stride) {
  FoldedBlocked(p, p.kernels, batch, input, in_stride, output, out_stride);
}

void FoldedF16Blocked(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
                      size_t out_stride) {
  FoldedBlocked(p, p.kernels_f16, batch, input, in_stride, output, out_stride);
}

void FoldedI8Pairs(const FoldedParams& p, uint32_t batch, const float* input, size_t in_stride, float* output,
                   size_t out_stride) {
  const uint32_t cin = p.in_channels;
  if ((cin != 2 && cin != 4) || size_t{p.window} * cin > 512) {  // shapes the asm does not take
    reference::FoldedI8Pairs(p, batch, input, in_stride, output, out_stride);
    return;
  }
  const auto steps = static_cast<int32_t>(p.steps), window = static_cast<int32_t>(p.window), left = static_cast<int32_t>(p.window_left);
  const size_t channels = p.out_channels;
  const size_t block_bytes = FoldedStoredRows(p) / 2 * 8;  // one 4-channel block: rows in pairs, 8 bytes each
  alignas(8) int16_t xq[kMaxWindowInputs];
  const int16_t* group_x[kMaxAlpha / 3 + 1];
  for (uint32_t b = 0; b < batch; ++b) {
    const float* x = input + b * in_stride;
    float* y = output + b * out_stride;
    const float sx = QuantiseWindow(x, static_cast<size_t>(steps) * cin, xq);
    FillLowest(y, channels);
    for (int32_t t = 0; t < steps;) {
      const size_t k = p.kernel_of_step[t];
      const int32_t d0 = FirstTap(t, left), d1 = EndTap(t, steps, window, left);
      int32_t end = t + 1;  // the run of positions with this kernel and these taps
      while (end < steps && p.kernel_of_step[end] == k && FirstTap(end, left) == d0 &&
             EndTap(end, steps, window, left) == d1)
        ++end;
      const auto pairs = static_cast<uint32_t>(static_cast<size_t>(d1 - d0) * cin / 2);
      const int8_t* wk = p.kernels_i8 + FoldedRow(p, k, static_cast<size_t>(d0)) / 2 * 8;
      const float* scale = p.scales + k * channels;
      const float* bias = p.bias + k * channels;
      // Interior runs (Cin 2): groups of three positions, a last group of two; one position left
      // over runs as an edge.
      const int32_t run = end - t;
      const int32_t triples = cin == 2 && pairs >= 2 && run >= 2 ? run / 3 : 0;
      const bool pair_group = cin == 2 && pairs >= 2 && run % 3 == 2;
      const int32_t grouped = 3 * triples + (pair_group ? 2 : 0);
      if (grouped > 0) {
        for (int32_t g = 0; g < triples; ++g) group_x[g] = xq + static_cast<size_t>(t + 3 * g - left + d0) * cin;
        const InteriorState st{group_x,
                               static_cast<uint32_t>(triples),
                               (pairs - 2) / 3,
                               (pairs - 2) % 3,
                               pair_group ? xq + static_cast<size_t>(t + 3 * triples - left + d0) * cin : nullptr,
                               (pairs - 2) / 2,
                               (pairs - 2) % 2};
        for (size_t c = 0; c < channels; c += 2) {
          const uint64_t m = InteriorI8(wk + (c / kTapPairsBlock) * block_bytes + (c % kTapPairsBlock) * 2, &st);
          const auto m0 = static_cast<int32_t>(static_cast<uint32_t>(m));
          const auto m1 = static_cast<int32_t>(static_cast<uint32_t>(m >> 32));
          y[c] = std::fmax(y[c], bias[c] + (scale[c] * sx) * static_cast<float>(m0));
          y[c + 1] = std::fmax(y[c + 1], bias[c + 1] + (scale[c + 1] * sx) * static_cast<float>(m1));
        }
      }
      if (t + grouped < end) {  // positions no group took: one at a time, every channel block
        const EdgeFn edge = EdgeFor(pairs);
        for (int32_t u = t + grouped; u < end; ++u) {
          const EdgeState st{scale,  bias, y, static_cast<uint32_t>(block_bytes - size_t{pairs} * 8), bias + channels,
                             xq + static_cast<size_t>(u - left + d0) * cin, (pairs - 1) / 4, 0};
          edge(wk, &st, sx);
        }
      }
      t = end;
    }
  }
}

}  // namespace trajcast::internal::cortex_m7
