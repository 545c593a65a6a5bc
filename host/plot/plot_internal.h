// Internal to trajcast_host's charts: shared between ticks.cc and axes.cc.
#ifndef TRAJCAST_HOST_PLOT_PLOT_INTERNAL_H_
#define TRAJCAST_HOST_PLOT_PLOT_INTERNAL_H_

#include <string>
#include <vector>

namespace trajcast::plot::internal {

// Labels for one axis's ticks in a single notation (fixed or scientific, whichever is narrower).
std::vector<std::string> FormatAxisTicks(const std::vector<double>& values, double step, bool log_axis);

}  // namespace trajcast::plot::internal

#endif  // TRAJCAST_HOST_PLOT_PLOT_INTERNAL_H_
