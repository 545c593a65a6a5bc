// Internal to trajcast_host's charts: axis ranges, ticks and the frame (margins, grid, labels)
// that maps data to canvas coordinates.
#ifndef TRAJCAST_HOST_PLOT_AXES_H_
#define TRAJCAST_HOST_PLOT_AXES_H_

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "host/plot/canvas.h"
#include "host/plot/plot.h"

namespace trajcast::plot::internal {

struct Range {
  double lo, hi;
};

struct Axis {
  double lo = 0, hi = 1;
  bool log = false;
  std::vector<double> ticks;
  std::vector<std::string> labels;
  std::vector<double> minor_ticks;  // log axes only
};

// Where an axis value lands on the canvas (continuous coordinates).
struct Frame {
  PlotArea area;
  Axis x, y;
  int scale = 1;  // text scale; line widths follow it
  double X(double v) const { return area.left + (v - x.lo) / (x.hi - x.lo) * (area.right - area.left); }
  double Y(double v) const {
    const double t = y.log ? (std::log10(v) - std::log10(y.lo)) / (std::log10(y.hi) - std::log10(y.lo))
                           : (v - y.lo) / (y.hi - y.lo);
    return area.bottom - t * (area.bottom - area.top);
  }
};

std::runtime_error ChartError(const std::string& title, const std::string& what);

// Fits [lo, hi] to the values with a margin (a fraction of the span; in log10 space on a log
// axis), then applies the caller's limits.
Range FitRange(const std::vector<double>& values, std::optional<double> set_lo, std::optional<double> set_hi,
               double margin, bool log, const std::string& title, const char* axis);

void SetLinearTicks(Axis& axis, int max_ticks);

void SetLogTicks(Axis& axis);

struct AxesText {
  std::string title, x_label, y_label;
};

int TextScaleFor(int width, int height);

// Lays out the frame (margins from the text), draws title, labels, grid, ticks and the frame
// border, and returns the mapping for the data.
Frame DrawAxes(Canvas& canvas, const AxesText& text, Range xr, Range yr, bool log_y);

// Dashed grey lines across the plot area at the markers inside the axis range.
void DrawMarkers(Canvas& canvas, const Frame& f, const std::vector<double>& vertical,
                 const std::vector<double>& horizontal);

void CheckSize(int width, int height, const std::string& what);

}  // namespace trajcast::plot::internal

#endif  // TRAJCAST_HOST_PLOT_AXES_H_
