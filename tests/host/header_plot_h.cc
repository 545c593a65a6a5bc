// plot.h compiles on its own (it is the first and only include here).
#include "host/plot/plot.h"

namespace trajcast::plot {
[[maybe_unused]] static const Series kHeaderCheckSeries{"label", {0.0}, {1.0}};
}  // namespace trajcast::plot
