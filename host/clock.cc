#include "host/clock.h"

#include <cstdlib>
#include <ctime>

namespace trajcast::host {

std::string UtcNow() {
  // SOURCE_DATE_EPOCH (reproducible-builds.org): a fixed stamp, so that the same inputs give
  // byte-identical outputs (the model file's provenance, the reports).
  std::time_t t = std::time(nullptr);
  if (const char* e = std::getenv("SOURCE_DATE_EPOCH"); e != nullptr && *e != '\0') {
    char* end = nullptr;
    const long long v = std::strtoll(e, &end, 10);
    if (*end == '\0' && v >= 0) t = static_cast<std::time_t>(v);
  }
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace trajcast::host
