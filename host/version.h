// The version the host tools (trajcast, firmware_sim) report and write into provenance. It must
// equal project(VERSION) in the top CMakeLists.txt; host/CMakeLists.txt refuses to configure
// otherwise.
#ifndef TRAJCAST_HOST_VERSION_H_
#define TRAJCAST_HOST_VERSION_H_
namespace trajcast {
inline constexpr const char* kToolVersion = "0.1.0";
}
#endif  // TRAJCAST_HOST_VERSION_H_
