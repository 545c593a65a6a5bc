// Minimal Cortex-M7 start-up for qemu's mps2-an500, and semihosting (ARM's Angel interface, bkpt
// 0xAB): the vector table, a reset handler that enables the FPU, copies .data, zeroes .bss and runs
// static constructors, then main's result is reported with SYS_EXIT. No C library start-up, no heap.
#include <cstddef>
#include <cstdint>

#include "cross/cortex-m7/semihost.h"

extern "C" {
extern uint32_t __data_load, __data_start, __data_end, __bss_start, __bss_end, __stack_top;
extern void (*__init_array_start[])(), (*__init_array_end[])();
int main();
void ResetHandler();
void FaultHandler();
}

namespace {

int32_t Semihost(int32_t op, const void* arg) {
  register int32_t r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

constexpr int32_t kSysWrite0 = 0x04;
constexpr int32_t kSysExit = 0x18;
constexpr int32_t kSysExitExtended = 0x20;
constexpr int32_t kApplicationExit = 0x20026;  // ADP_Stopped_ApplicationExit
constexpr int32_t kRunTimeError = 0x20023;     // ADP_Stopped_RunTimeErrorUnknown

}  // namespace

namespace trajcast::semihost {

void Write(const char* text) { Semihost(kSysWrite0, text); }

[[noreturn]] void Exit(int code) {
  // SYS_EXIT_EXTENDED carries the code; qemu maps plain SYS_EXIT to 0 (application exit) or 1.
  const int32_t block[2] = {kApplicationExit, code};
  Semihost(kSysExitExtended, block);
  Semihost(kSysExit, reinterpret_cast<const void*>(static_cast<uintptr_t>(code == 0 ? kApplicationExit : kRunTimeError)));
  for (;;) {
  }
}

}  // namespace trajcast::semihost

extern "C" void ResetHandler() {
  // CPACR: full access to CP10 and CP11 (the FPU) before any floating-point instruction.
  *reinterpret_cast<volatile uint32_t*>(0xE000ED88u) |= 0xFu << 20;
  asm volatile("dsb\n isb" ::: "memory");
  for (uint32_t *src = &__data_load, *dst = &__data_start; dst < &__data_end;) *dst++ = *src++;
  for (uint32_t* p = &__bss_start; p < &__bss_end;) *p++ = 0;
  for (auto** f = __init_array_start; f < __init_array_end; ++f) (**f)();
  trajcast::semihost::Exit(main());
}

extern "C" void FaultHandler() {
  trajcast::semihost::Write("FAIL: hard fault\n");
  trajcast::semihost::Exit(3);
}

// Initial stack pointer, reset, then NMI, HardFault, MemManage, BusFault, UsageFault.
__attribute__((section(".vectors"), used)) const void* const kVectors[8] = {
    &__stack_top, reinterpret_cast<const void*>(&ResetHandler), reinterpret_cast<const void*>(&FaultHandler),
    reinterpret_cast<const void*>(&FaultHandler), reinterpret_cast<const void*>(&FaultHandler),
    reinterpret_cast<const void*>(&FaultHandler), reinterpret_cast<const void*>(&FaultHandler), nullptr};
