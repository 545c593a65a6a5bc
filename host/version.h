// The version the host tools (trajcast, firmware_sim) report and write into provenance and reports:
// the release's, project(VERSION) in the top CMakeLists.txt, through the runtime's generated
// trajcast/version.h (so tools, runtime and packages cannot disagree).
#ifndef TRAJCAST_HOST_VERSION_H_
#define TRAJCAST_HOST_VERSION_H_
#include <string>

#include "trajcast/forecaster.h"
#include "trajcast/version.h"

namespace trajcast {
inline constexpr const char* kToolVersion = TRAJCAST_VERSION_STRING;

// "PROGRAM VERSION (model schema MAJOR.MINOR)": the release, and the newest model file version
// this build reads and writes (older ones are read too; schemas/README.md).
inline std::string VersionLine(const std::string& program) {
  return program + " " + kToolVersion + " (model schema " + std::to_string(kSchemaMajor) + "." +
         std::to_string(kSchemaMinor) + ")";
}
}  // namespace trajcast
#endif  // TRAJCAST_HOST_VERSION_H_
