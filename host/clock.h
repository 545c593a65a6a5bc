// Wall-clock time as the host tools stamp their outputs (provenance, reports).
#ifndef TRAJCAST_HOST_CLOCK_H_
#define TRAJCAST_HOST_CLOCK_H_

#include <string>

namespace trajcast::host {

std::string UtcNow();  // ISO 8601, e.g. "2026-12-16T06:00:00Z"; SOURCE_DATE_EPOCH (seconds) when set

}  // namespace trajcast::host

#endif  // TRAJCAST_HOST_CLOCK_H_
