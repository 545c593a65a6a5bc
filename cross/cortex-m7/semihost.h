// Semihosting output and exit for the bare-metal test image (cross/cortex-m7/startup.cc).
#ifndef TRAJCAST_CROSS_CORTEX_M7_SEMIHOST_H_
#define TRAJCAST_CROSS_CORTEX_M7_SEMIHOST_H_

#include <cstdint>

namespace trajcast::semihost {
void Write(const char* text);  // NUL-terminated, to the host's stdout
[[noreturn]] void Exit(int code);  // qemu exits with this status

// v in decimal, without printf (newlib's would pull in the heap).
inline void WriteUint(uint64_t v) {
  char buf[24];
  int k = 23;
  buf[k] = '\0';
  do {
    buf[--k] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v && k > 0);
  Write(buf + k);
}
}  // namespace trajcast::semihost

#endif  // TRAJCAST_CROSS_CORTEX_M7_SEMIHOST_H_
