// trajcast_host's charts: a small PNG chart writer for learning curves, trajectory plots, error-vs-horizon
// plots and latency histograms. Standard library + libpng only (the firmware simulator links it,
// so no OpenCV, no Eigen). Rendering is deterministic: same input, same bytes.
//
// Every Write*Png writes the file atomically (formats/atomic_file.h) and throws
// std::runtime_error naming the path on failure; then no temporary remains and a file already at
// the path is left as it was.
// Text uses an embedded bitmap font (5x9 glyphs in a 6x10 cell, printable ASCII 32..126, anything
// else drawn as '?'): labels at x1, titles at x2; on images of at least 1600x1000 text, line
// widths and markers double.
// No global state: separate charts may be rendered on separate threads at once.
#ifndef TRAJCAST_HOST_PLOT_PLOT_H_
#define TRAJCAST_HOST_PLOT_PLOT_H_

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace trajcast::plot {

struct Color {
  uint8_t r, g, b;
};
inline bool operator==(Color a, Color b) { return a.r == b.r && a.g == b.g && a.b == b.b; }
inline bool operator!=(Color a, Color b) { return !(a == b); }

// The default series colours, in order: Okabe-Ito (colour-blind friendly), with black and the
// faint yellow moved last. Series without a colour take PaletteColor(index of the series),
// wrapping around.
Color PaletteColor(std::size_t index);
inline constexpr std::size_t kPaletteSize = 8;

enum class Style { kLine, kPoints, kLinePoints, kDashed };

// One curve. x and y must have the same length (checked, throws). A NaN or infinite x or y
// skips the point and breaks the line there; on a log axis so does y <= 0.
struct Series {
  // Every member has a default, so Series{"label", x, y} compiles cleanly under -Wextra.
  std::string label{};  // empty: not shown in the legend
  std::vector<double> x{}, y{};
  Style style = Style::kLine;
  std::optional<Color> color{};
};

struct Chart {
  std::string title{}, x_label{}, y_label{};
  std::vector<Series> series{};
  bool log_y = false;  // log10 y axis; non-positive values are skipped
  // Axis limits; unset ones fit the data and the markers with a small margin (2 % of the range in
  // x, 5 % in y). When x_min or x_max is set, y fits only the points inside the x limits.
  std::optional<double> y_min{}, y_max{}, x_min{}, x_max{};
  std::vector<double> vertical_markers{};    // dashed grey lines at these x (e.g. the alpha boundary)
  std::vector<double> horizontal_markers{};  // dashed grey lines at these y (e.g. a budget)
};

// Bars between consecutive bin_edges: bin_edges.size() == counts.size() + 1, edges increasing
// (checked, throws). With log_y, empty bins are not drawn.
struct Histogram {
  std::string title{}, x_label{}, y_label{};
  std::vector<double> bin_edges{};
  std::vector<double> counts{};
  bool log_y = false;
  std::vector<double> vertical_markers{};  // e.g. the per-frame budget, or p50/p99
  std::optional<Color> color{};            // default PaletteColor(0)
};

// Bins samples into `bins` equal bins over [lo, hi] (defaults: the finite min and max of the
// samples); samples outside are dropped, NaNs ignored. bins >= 1 (throws otherwise).
Histogram BinSamples(const std::vector<double>& samples, int bins, std::optional<double> lo = {},
                     std::optional<double> hi = {});

// Writes a width x height PNG atomically, throws std::runtime_error naming the path on failure.
void WriteChartPng(const Chart& chart, const std::string& path, int width = 960, int height = 600);
// Several charts in a grid, row-major, `columns` per row (e.g. x and y panels of one trajectory,
// or one panel per horizon block). Image size: columns*panel_width x rows*panel_height.
void WritePanelsPng(const std::vector<Chart>& charts, int columns, const std::string& path,
                    int panel_width = 640, int panel_height = 420);
void WriteHistogramPng(const Histogram& h, const std::string& path, int width = 960, int height = 600);

// ---- lower level: raster, encoding, ticks (used by the writers above; exposed for tests and for
// callers that composite their own images) ----

// 8-bit RGB raster, row-major, rgb.size() == 3 * width * height.
struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb{};
  Color At(int x, int y) const {
    const std::size_t i =
        3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x));
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

// The plot area (inside the axes) of a rendered chart, in pixels, half-open: [left, right) x
// [top, bottom).
struct PlotArea {
  int left = 0, top = 0, right = 0, bottom = 0;
};

// Renders into a new image; width and height must be within 64..16384 (throws otherwise).
// plot_area, if given, receives where the data was drawn.
Image RenderChart(const Chart& chart, int width, int height, PlotArea* plot_area = nullptr);
Image RenderHistogram(const Histogram& h, int width, int height, PlotArea* plot_area = nullptr);
// Encodes as an 8-bit RGB PNG (no interlace). Throws on a malformed image.
std::vector<uint8_t> EncodePng(const Image& image);

// "Nice" axis ticks: values are multiples of step, step is 1, 2 or 5 x 10^k, the first tick is
// <= lo and the last >= hi (so the axis can be widened to [values.front(), values.back()]), and
// there are at most max_ticks + 1 values (max_ticks < 1 counts as 1). lo == hi (a single value)
// gets a small range around it. Non-finite input, or |lo| or |hi| above 1e306, throws.
struct Ticks {
  std::vector<double> values{};
  double step = 0;
};
Ticks NiceTicks(double lo, double hi, int max_ticks = 8);
// Log10 axis ticks for [lo, hi] (lo > 0): the powers of ten inside the range, thinned to every
// 2nd/5th/10th/... decade when there are more than 8, plus 2 and 5 x 10^k when fewer than four
// powers of ten fall inside; linear nice ticks when that still gives fewer than two. Ticks are
// within [lo, hi].
std::vector<double> LogTicks(double lo, double hi);
// Tick label text: shortest of fixed / scientific that shows the value at the step's precision,
// e.g. 0.25, 1500, -3, 1e-06, 2.5e+09. Values within step*1e-9 of zero print "0".
std::string FormatTick(double value, double step);

}  // namespace trajcast::plot

#endif  // TRAJCAST_HOST_PLOT_PLOT_H_
