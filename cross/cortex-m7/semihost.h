// Semihosting output and exit for the bare-metal test image (cross/cortex-m7/startup.cc).
#ifndef TRAJCAST_CROSS_CORTEX_M7_SEMIHOST_H_
#define TRAJCAST_CROSS_CORTEX_M7_SEMIHOST_H_

namespace trajcast::semihost {
void Write(const char* text);  // NUL-terminated, to the host's stdout
[[noreturn]] void Exit(int code);  // qemu exits with this status
}  // namespace trajcast::semihost

#endif  // TRAJCAST_CROSS_CORTEX_M7_SEMIHOST_H_
