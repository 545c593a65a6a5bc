/* A qemu TCG plugin (API version 1, qemu 7.2) that counts guest instructions executed and
 * estimates Cortex-M7 cycles from a per-class cost table, and prints both each time the guest
 * enters the function at `mark=ADDR` (hex): "insn_count mark N: INSNS CYCLES". At exit it prints
 * the totals. Instructions are exact (counted per translated block); cycles are an ESTIMATE:
 * qemu does not model the pipeline, caches, TCM or flash wait states, so the plugin charges each
 * instruction by class and pairs neighbours the M7 can dual-issue.
 *
 * The cost table (per instruction, single-cycle unless stated), after the public measurements:
 *  [Q] quinapalus.com, "Cortex-M7 instruction cycle counts, timings, and dual-issue combinations"
 *      (STM32H730 at 480 MHz, caches on, SysTick-timed sequences of 4 and 14 copies):
 *      ALU, MAC (MUL/MLA/SMLAD/SMUAD...), loads and stores, and single-precision FP arithmetic
 *      (VADD/VMUL/VFMA/VCVT/VMAXNM) each issue in one cycle; two instructions dual-issue when
 *      they are independent and use different resources (one load/store port, one MAC unit, one
 *      FPU pipe); multiple-register transfers move 64 bits per cycle.
 *  [M] Observations published on Mastodon (#CortexM7) by a reverse engineer: only one
 *      shifted-operand instruction per cycle, and sign/zero extensions (SXTB16, UXTB...) count
 *      as shifted-operand; DSP/SIMD instructions (SMLAD, SXTB16...) dual-issue only as the first
 *      (lower-address) instruction of a pair.
 *  [T] Arm Cortex-M7 Technical Reference Manual (DDI 0489), 6-stage dual-issue pipeline with a
 *      branch target address cache.
 * Classes and charges here:
 *   alu, shift (shifted operand / extend), mac, load, store, fp, vmov (core <-> FPU): 1 cycle,
 *     paired as above (a second instruction joins the first when the pair is allowed and it reads
 *     no register the first writes; pairs form inside a translated block, and no latency stall
 *     is charged);
 *   LDM/STM/PUSH/POP/VLDM/VSTM/VPUSH/VPOP/LDRD/STRD of n words: max(1, ceil(n / 2)) cycles [Q],
 *     never paired;
 *   VDIV / VSQRT: 14 cycles, SDIV / UDIV: 8 (worst-case order, not on the forecast path);
 *   branches: a direct branch predicted right costs its issue cycle; predicted wrong (static
 *     rule for the estimate: backward conditional branches predicted taken, forward not taken)
 *     adds 4 cycles; an indirect branch (BX, POP {pc}, BLX reg, LDR pc) adds 4 [T: pipeline
 *     depth; an assumption, not a measurement]. Taken / not taken is read at run time from
 *     the next block executed.
 * Build: cc -shared -fPIC -O2 -o libtrajcast_insn_count.so qemu_insn_count.c
 * Run:   qemu-system-arm ... -plugin ./libtrajcast_insn_count.so,mark=0x1234[,profile=1]
 *        (profile=1 also prints every block's runs and cost at exit, for a per-function profile)
 * The few qemu-plugin.h declarations it needs are restated here (Debian ships no header). */
#include <ctype.h>
#include <inttypes.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef uint64_t qemu_plugin_id_t;
struct qemu_plugin_tb;
struct qemu_plugin_insn;
typedef struct qemu_info_t qemu_info_t;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS };
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb* tb);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void* userdata);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void* userdata);
void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
void qemu_plugin_register_vcpu_tb_exec_cb(struct qemu_plugin_tb* tb, qemu_plugin_vcpu_udata_cb_t cb,
                                          enum qemu_plugin_cb_flags flags, void* userdata);
void qemu_plugin_register_vcpu_tb_exec_inline(struct qemu_plugin_tb* tb, enum qemu_plugin_op op, void* ptr,
                                              uint64_t imm);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb* tb);
uint64_t qemu_plugin_tb_vaddr(const struct qemu_plugin_tb* tb);
struct qemu_plugin_insn* qemu_plugin_tb_get_insn(const struct qemu_plugin_tb* tb, size_t idx);
uint64_t qemu_plugin_insn_vaddr(const struct qemu_plugin_insn* insn);
size_t qemu_plugin_insn_size(const struct qemu_plugin_insn* insn);
char* qemu_plugin_insn_disas(const struct qemu_plugin_insn* insn);
void qemu_plugin_outs(const char* string);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void* userdata);

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

static uint64_t g_insns;   /* one vCPU: no race */
static uint64_t g_cycles;  /* the estimate */
static uint64_t g_mark;    /* the marker function's address, Thumb bit cleared */
static uint64_t g_marks;

enum Class { kAlu, kShift, kMac, kLoad, kStore, kFp, kVmov, kMulti, kLong, kBranch };

/* What one translated block costs and how it ends (the branch penalty needs the next block). */
struct Block {
  uint64_t cycles;       /* issue cycles of its instructions, dual-issue applied */
  uint64_t end;          /* address after its last instruction (the fall-through) */
  uint64_t target;       /* a conditional branch's target, 0 when unknown */
  int conditional;       /* ends in a conditional branch */
};
static const struct Block* g_prev;

static int StartsWith(const char* s, const char* p) { return strncmp(s, p, strlen(p)) == 0; }

/* Registers named in an operand string (capstone's names: r0-r12, sb, sl, fp, ip, sp, lr, pc; s0-s31,
 * d0-d15 as two singles), as bits: core 0-15, single 16-47. */
static uint64_t RegBits(const char* ops, int first_only) {
  uint64_t bits = 0;
  static const char* kNames[] = {"sb", "sl", "fp", "ip", "sp", "lr", "pc"};
  static const int kNums[] = {9, 10, 11, 12, 13, 14, 15};
  for (const char* p = ops; *p;) {
    if (!isalpha((unsigned char)*p) || (p > ops && isalnum((unsigned char)p[-1]))) {
      ++p;
      continue;
    }
    uint64_t b = 0;
    int len = 0;
    if ((p[0] == 'r' || p[0] == 's' || p[0] == 'd') && isdigit((unsigned char)p[1])) {
      const int n = atoi(p + 1);
      len = 1 + (n >= 10 ? 2 : 1);
      if (p[0] == 'r' && n < 16) b = 1ull << n;
      if (p[0] == 's' && n < 32) b = 1ull << (16 + n);
      if (p[0] == 'd' && n < 16) b = 3ull << (16 + 2 * n);
    } else {
      for (int i = 0; i < 7; ++i) {
        if (strncmp(p, kNames[i], 2) == 0 && !isalnum((unsigned char)p[2])) b = 1ull << kNums[i], len = 2;
      }
    }
    if (len == 0) {
      while (isalnum((unsigned char)*p)) ++p;
      continue;
    }
    if (isalnum((unsigned char)p[len])) {  /* part of a longer word */
      p += len;
      continue;
    }
    bits |= b;
    if (first_only && bits) return bits;
    p += len;
  }
  return bits;
}

static int PopCount(uint64_t v) { return __builtin_popcountll(v); }

/* The mnemonic without its width / type suffixes (".w", ".f32"...). */
static void Mnemonic(const char* text, char* out, size_t n, const char** ops) {
  size_t i = 0;
  while (text[i] && !isspace((unsigned char)text[i]) && text[i] != '.' && i + 1 < n) out[i] = text[i], ++i;
  out[i] = '\0';
  const char* p = text + i;
  while (*p && !isspace((unsigned char)*p)) ++p;
  while (isspace((unsigned char)*p)) ++p;
  *ops = p;
}

static int IsConditionalBranch(const char* m) {
  static const char* kCond[] = {"eq", "ne", "cs", "cc", "hs", "lo", "mi", "pl", "vs", "vc",
                                "hi", "ls", "ge", "lt", "gt", "le"};
  if (strcmp(m, "cbz") == 0 || strcmp(m, "cbnz") == 0) return 1;
  if (m[0] != 'b' || strlen(m) != 3) return 0;
  for (int i = 0; i < 16; ++i) {
    if (strcmp(m + 1, kCond[i]) == 0) return 1;
  }
  return 0;
}

struct Insn {
  enum Class cls;
  int cycles;
  int dsp;          /* DSP / SIMD: pairs only as the first of two [M] */
  uint64_t writes;  /* registers it writes */
  uint64_t reads;
};

static struct Insn Classify(const char* text) {
  char m[16];
  const char* ops;
  Mnemonic(text, m, sizeof m, &ops);
  struct Insn in = {kAlu, 1, 0, 0, 0};
  const uint64_t all = RegBits(ops, 0), first = RegBits(ops, 1);
  in.writes = first;
  in.reads = all & ~first;
  if (strcmp(m, "b") == 0 || strcmp(m, "bl") == 0 || strcmp(m, "bx") == 0 || strcmp(m, "blx") == 0 ||
      IsConditionalBranch(m)) {
    in.cls = kBranch, in.writes = 0, in.reads = all;
  } else if (StartsWith(m, "ldm") || StartsWith(m, "stm") || StartsWith(m, "push") || StartsWith(m, "pop") ||
             StartsWith(m, "vldm") || StartsWith(m, "vstm") || StartsWith(m, "vpush") || StartsWith(m, "vpop") ||
             StartsWith(m, "ldrd") || StartsWith(m, "strd")) {
    const char* list = strchr(ops, '{');
    int words = list ? PopCount(RegBits(list, 0)) : 2;  /* LDRD / STRD: two words */
    if (!list && (StartsWith(m, "ldrd") || StartsWith(m, "strd"))) words = 2;
    in.cls = kMulti;
    in.cycles = words > 2 ? (words + 1) / 2 : 1;
    in.writes = (m[0] == 'l' || StartsWith(m, "pop") || StartsWith(m, "vldm") || StartsWith(m, "vpop")) ? all : 0;
    in.reads = all;
  } else if (m[0] == 'v') {
    if (StartsWith(m, "vldr")) {
      in.cls = kLoad;
    } else if (StartsWith(m, "vstr")) {
      in.cls = kStore, in.writes = 0, in.reads = all;
    } else if (StartsWith(m, "vdiv") || StartsWith(m, "vsqrt")) {
      in.cls = kLong, in.cycles = 14;
    } else if (strcmp(m, "vmov") == 0 && (all & 0xffffull) != 0) {
      in.cls = kVmov;
    } else {
      in.cls = kFp;  /* vadd, vmul, vfma, vcvt*, vmaxnm, vcmp, vmrs, vabs, vneg, vmov between FP registers */
      if (StartsWith(m, "vfma") || StartsWith(m, "vfms") || StartsWith(m, "vmla") || StartsWith(m, "vmls"))
        in.reads = all;  /* the accumulator is read too */
    }
  } else if (StartsWith(m, "ldr") || StartsWith(m, "ldrex")) {
    in.cls = kLoad;
  } else if (StartsWith(m, "str")) {
    in.cls = kStore, in.writes = 0, in.reads = all;
  } else if (strcmp(m, "sdiv") == 0 || strcmp(m, "udiv") == 0) {
    in.cls = kLong, in.cycles = 8;
  } else if (StartsWith(m, "mul") || StartsWith(m, "mla") || StartsWith(m, "mls") || StartsWith(m, "smla") ||
             StartsWith(m, "smul") || StartsWith(m, "smua") || StartsWith(m, "smus") || StartsWith(m, "smls") ||
             StartsWith(m, "smmla") || StartsWith(m, "smmul") || StartsWith(m, "umul") || StartsWith(m, "umla") ||
             StartsWith(m, "smlal") || StartsWith(m, "umaal")) {
    in.cls = kMac;
    in.dsp = StartsWith(m, "smla") || StartsWith(m, "smua") || StartsWith(m, "smus") || StartsWith(m, "smls");
    if (StartsWith(m, "smla") || StartsWith(m, "mla") || StartsWith(m, "mls") || StartsWith(m, "smls")) in.reads = all;
  } else if (StartsWith(m, "sxt") || StartsWith(m, "uxt") || StartsWith(m, "ubfx") || StartsWith(m, "sbfx") ||
             StartsWith(m, "bfi") || StartsWith(m, "bfc") || StartsWith(m, "rev") || StartsWith(m, "rbit") ||
             strstr(ops, "lsl") || strstr(ops, "lsr") || strstr(ops, "asr") || strstr(ops, "ror")) {
    in.cls = kShift;
    in.dsp = StartsWith(m, "sxtb16") || StartsWith(m, "uxtb16") || StartsWith(m, "sxtab16") || StartsWith(m, "rev");
  }
  if (strcmp(m, "cmp") == 0 || strcmp(m, "cmn") == 0 || strcmp(m, "tst") == 0 || strcmp(m, "teq") == 0 ||
      strcmp(m, "it") == 0 || StartsWith(m, "it")) {
    in.reads = all, in.writes = 0;
  }
  /* Indirect branches: BX / BLX register, POP or LDM into pc, LDR pc. */
  if ((in.cls == kMulti || in.cls == kLoad) && (in.writes & (1ull << 15))) in.cls = kBranch, in.cycles = 1 + 4;
  if (in.cls == kBranch && (strcmp(m, "bx") == 0 || strcmp(m, "blx") == 0)) in.cycles = 1 + 4;
  return in;
}

/* Whether b may issue in the same cycle as a (a first). */
static int CanPair(const struct Insn* a, const struct Insn* b) {
  if (a->cycles != 1 || b->cycles != 1) return 0;
  if (a->cls == kMulti || b->cls == kMulti || a->cls == kLong || b->cls == kLong) return 0;
  if (a->cls == kBranch) return 0;          /* the second would be after a taken branch */
  if (b->dsp) return 0;                     /* [M] */
  if (b->reads & a->writes) return 0;       /* data dependency */
  if (b->writes & a->writes) return 0;
  const int mem_a = a->cls == kLoad || a->cls == kStore, mem_b = b->cls == kLoad || b->cls == kStore;
  if (mem_a && mem_b) return 0;             /* one load/store port */
  if (a->cls == kMac && b->cls == kMac) return 0;
  if ((a->cls == kFp || a->cls == kVmov) && (b->cls == kFp || b->cls == kVmov)) return 0;
  if (a->cls == kShift && b->cls == kShift) return 0;  /* [M] */
  return 1;
}

static uint64_t HexAfter(const char* s) {
  const char* p = strstr(s, "#0x");
  return p ? strtoull(p + 3, NULL, 16) : 0;
}

static void OnMark(unsigned int vcpu, void* userdata) {
  (void)vcpu, (void)userdata;
  char line[128];
  snprintf(line, sizeof line, "insn_count mark %" PRIu64 ": %" PRIu64 " %" PRIu64 "\n", g_marks++, g_insns, g_cycles);
  qemu_plugin_outs(line);
}

/* The block's start, for the branch outcome of the block before it. */
struct Entry {
  struct Block block;
  uint64_t start;
  uint64_t insns;       /* instructions of the block */
  uint64_t execs;       /* times run (profile=1) */
  uint64_t penalties;   /* branch penalty cycles charged on entering it (profile=1) */
  struct Entry* next;   /* every translated block (profile=1) */
};
static int g_profile;
static struct Entry* g_entries;

static void OnEntry(unsigned int vcpu, void* userdata) {
  (void)vcpu;
  struct Entry* e = userdata;
  if (g_prev && g_prev->conditional) {
    const int taken = e->start != g_prev->end;
    const int backward = g_prev->target != 0 && g_prev->target < g_prev->end;
    if (taken != backward) {  /* mispredicted under the static rule */
      g_cycles += 4;
      if (g_profile && g_marks > 0) e->penalties += 4;
    }
  }
  if (g_profile && g_marks > 0) e->execs++;  /* from the first mark on: the forecasts, not Init */
  g_cycles += e->block.cycles;
  g_prev = &e->block;
}

static void OnTranslate(qemu_plugin_id_t id, struct qemu_plugin_tb* tb) {
  (void)id;
  const size_t n = qemu_plugin_tb_n_insns(tb);
  struct Entry* e = calloc(1, sizeof *e);  /* host memory of the plugin, kept for the run */
  if (!e) return;
  e->start = qemu_plugin_tb_vaddr(tb);
  e->insns = n;
  if (g_profile) e->next = g_entries, g_entries = e;
  struct Insn prev = {kLong, 2, 0, 0, 0};
  int prev_open = 0;  /* the previous instruction issued alone so far: the next may join it */
  for (size_t i = 0; i < n; ++i) {
    struct qemu_plugin_insn* insn = qemu_plugin_tb_get_insn(tb, i);
    char* text = qemu_plugin_insn_disas(insn);
    const struct Insn in = text ? Classify(text) : (struct Insn){kAlu, 1, 0, 0, 0};
    if (prev_open && CanPair(&prev, &in)) {
      prev_open = 0;  /* dual-issued: no cycle of its own */
    } else {
      e->block.cycles += (uint64_t)in.cycles;
      prev_open = in.cycles == 1;
    }
    prev = in;
    if (i + 1 == n) {
      e->block.end = qemu_plugin_insn_vaddr(insn) + qemu_plugin_insn_size(insn);
      if (text) {
        char m[16];
        const char* ops;
        Mnemonic(text, m, sizeof m, &ops);
        e->block.conditional = IsConditionalBranch(m);
        e->block.target = e->block.conditional ? HexAfter(ops) : 0;
      }
    }
    free(text);
  }
  qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &g_insns, n);
  if (g_mark != 0 && e->start == g_mark) qemu_plugin_register_vcpu_tb_exec_cb(tb, OnMark, QEMU_PLUGIN_CB_NO_REGS, NULL);
  qemu_plugin_register_vcpu_tb_exec_cb(tb, OnEntry, QEMU_PLUGIN_CB_NO_REGS, e);
}

static void OnExit(qemu_plugin_id_t id, void* userdata) {
  (void)id, (void)userdata;
  char line[96];
  snprintf(line, sizeof line, "insn_count total: %" PRIu64 " %" PRIu64 "\n", g_insns, g_cycles);
  qemu_plugin_outs(line);
  /* profile=1: per block run since the first mark, "insn_count block START EXECS INSNS CYCLES
   * PENALTY" (instructions and issue cycles of one run, branch penalty cycles of all runs), to
   * attribute to symbols. */
  for (const struct Entry* e = g_entries; e; e = e->next) {
    if (e->execs == 0) continue;
    snprintf(line, sizeof line, "insn_count block %" PRIx64 " %" PRIu64 " %" PRIu64 " %" PRIu64 " %" PRIu64 "\n",
             e->start, e->execs, e->insns, e->block.cycles, e->penalties);
    qemu_plugin_outs(line);
  }
}

__attribute__((visibility("default"))) int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t* info,
                                                               int argc, char** argv) {
  (void)info;
  for (int i = 0; i < argc; ++i) {
    if (strncmp(argv[i], "mark=", 5) == 0) g_mark = strtoull(argv[i] + 5, NULL, 16) & ~(uint64_t)1;
    if (strcmp(argv[i], "profile=1") == 0) g_profile = 1;
  }
  qemu_plugin_register_vcpu_tb_trans_cb(id, OnTranslate);
  qemu_plugin_register_atexit_cb(id, OnExit, NULL);
  return 0;
}
