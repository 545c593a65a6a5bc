#ifndef TRAJCAST_TOOLCHAIN_VERSION_H_
#define TRAJCAST_TOOLCHAIN_VERSION_H_
namespace trajcast {
inline constexpr const char* kToolVersion = "0.1.0";
}
#endif  // TRAJCAST_TOOLCHAIN_VERSION_H_
