/* A qemu TCG plugin (API version 1, qemu 7.2) that counts guest instructions executed and prints
 * the running count each time the guest enters the function at `mark=ADDR` (hex), so the
 * instructions between two marks can be read off: "insn_count mark N: TOTAL". At exit it prints
 * the total. Instructions are counted per translated block (inline add of its length at block
 * entry), exact for code that runs to the end of its blocks. Instructions, not cycles: qemu does
 * not model the pipeline, caches or flash wait states.
 * Build: cc -shared -fPIC -O2 -o libtrajcast_insn_count.so qemu_insn_count.c
 * Run:   qemu-system-arm ... -plugin ./libtrajcast_insn_count.so,mark=0x1234
 * The few qemu-plugin.h declarations it needs are restated here (Debian ships no header). */
#include <inttypes.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef uint64_t qemu_plugin_id_t;
struct qemu_plugin_tb;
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
void qemu_plugin_outs(const char* string);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void* userdata);

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

static uint64_t g_insns;  /* one vCPU: no race */
static uint64_t g_mark;   /* the marker function's address, Thumb bit cleared */
static uint64_t g_marks;

static void OnMark(unsigned int vcpu, void* userdata) {
  (void)vcpu, (void)userdata;
  char line[96];
  snprintf(line, sizeof line, "insn_count mark %" PRIu64 ": %" PRIu64 "\n", g_marks++, g_insns);
  qemu_plugin_outs(line);
}

static void OnTranslate(qemu_plugin_id_t id, struct qemu_plugin_tb* tb) {
  (void)id;
  qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &g_insns, qemu_plugin_tb_n_insns(tb));
  if (g_mark != 0 && qemu_plugin_tb_vaddr(tb) == g_mark) {
    qemu_plugin_register_vcpu_tb_exec_cb(tb, OnMark, QEMU_PLUGIN_CB_NO_REGS, NULL);
  }
}

static void OnExit(qemu_plugin_id_t id, void* userdata) {
  (void)id, (void)userdata;
  char line[64];
  snprintf(line, sizeof line, "insn_count total: %" PRIu64 "\n", g_insns);
  qemu_plugin_outs(line);
}

__attribute__((visibility("default"))) int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t* info,
                                                               int argc, char** argv) {
  (void)info;
  for (int i = 0; i < argc; ++i) {
    if (strncmp(argv[i], "mark=", 5) == 0) g_mark = strtoull(argv[i] + 5, NULL, 16) & ~(uint64_t)1;
  }
  qemu_plugin_register_vcpu_tb_trans_cb(id, OnTranslate);
  qemu_plugin_register_atexit_cb(id, OnExit, NULL);
  return 0;
}
