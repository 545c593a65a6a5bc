#include "host/plot/axes.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "host/plot/plot_internal.h"

namespace trajcast::plot::internal {

std::runtime_error ChartError(const std::string& title, const std::string& what) {
  return std::runtime_error("chart '" + title + "': " + what);
}

// Fits [lo, hi] to the values with a margin (a fraction of the span; in log10 space on a log
// axis), then applies the caller's limits.
Range FitRange(const std::vector<double>& values, std::optional<double> set_lo, std::optional<double> set_hi,
               double margin, bool log, const std::string& title, const char* axis) {
  const std::string name(axis);
  for (const auto& set : {set_lo, set_hi}) {
    if (set && !std::isfinite(*set)) throw ChartError(title, name + " limit is not finite");
    if (set && log && *set <= 0.0) throw ChartError(title, name + " limit must be positive on a log axis");
  }
  if (set_lo && set_hi && !(*set_lo < *set_hi)) {
    throw ChartError(title, name + "_min must be below " + name + "_max");
  }
  auto to = [log](double v) { return log ? std::log10(v) : v; };
  auto from = [log](double v) { return log ? std::pow(10.0, v) : v; };
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : values) lo = std::min(lo, to(v)), hi = std::max(hi, to(v));
  if (lo > hi) {  // no data
    lo = 0.0, hi = 1.0;
  } else if (hi - lo <= 1e-12 * std::max(std::fabs(lo), std::fabs(hi))) {  // one value
    const double half = log ? 0.5 : (lo == 0.0 ? 1.0 : 0.1 * std::fabs(lo));
    lo -= half, hi += half;
  } else {
    const double pad = margin * (hi - lo);
    lo -= pad, hi += pad;
  }
  if (set_lo) lo = to(*set_lo);
  if (set_hi) hi = to(*set_hi);
  if (!(lo < hi)) {  // one limit set beyond all the data
    const double span = log ? 1.0 : std::max(1.0, 0.1 * std::max(std::fabs(lo), std::fabs(hi)));
    if (set_lo)
      hi = lo + span;
    else
      lo = hi - span;
  }
  const Range r{from(lo), from(hi)};
  if (!std::isfinite(r.lo) || !std::isfinite(r.hi) || !(r.lo < r.hi)) {
    throw ChartError(title, name + " range of the data cannot be drawn");
  }
  return r;
}

void SetLinearTicks(Axis& axis, int max_ticks) {
  const Ticks t = NiceTicks(axis.lo, axis.hi, max_ticks);
  const double eps = 1e-9 * (axis.hi - axis.lo);
  axis.ticks.clear();
  for (double v : t.values) {
    if (v >= axis.lo - eps && v <= axis.hi + eps) axis.ticks.push_back(v);
  }
  axis.labels = FormatAxisTicks(axis.ticks, t.step, false);
}

void SetLogTicks(Axis& axis) {
  axis.ticks = LogTicks(axis.lo, axis.hi);
  axis.labels = FormatAxisTicks(axis.ticks, 0.0, true);
  axis.minor_ticks.clear();
  const double decades = std::log10(axis.hi) - std::log10(axis.lo);
  if (decades >= 1.0 && decades <= 8.0) {
    for (int k = static_cast<int>(std::floor(std::log10(axis.lo))); k <= std::ceil(std::log10(axis.hi));
         ++k) {
      for (int m = 2; m <= 9; ++m) {
        const double v = m * std::pow(10.0, k);
        if (v > axis.lo && v < axis.hi) axis.minor_ticks.push_back(v);
      }
    }
  }
}

int TextScaleFor(int width, int height) { return (width >= 1600 && height >= 1000) ? 2 : 1; }

namespace {

// The spacing of the frame's text, from the text scale s.
struct Spacing {
  int margin, tick_len, gap;
  explicit Spacing(int s) : margin(10 * s), tick_len(4 * s), gap(3 * s) {}
};

// Where the axis labels go: rows above the frame (y) and below it (x).
struct LabelRows {
  int y_label_top = 0, x_label_top = 0;
};

// Draws the title and lays out the frame: margins from the text, then the ticks of both axes (the
// y labels set the left margin; the x axis gets as many ticks as fit without the labels touching).
Frame LayOutFrame(Canvas& canvas, const AxesText& text, Range xr, Range yr, bool log_y, LabelRows* rows) {
  const int s = TextScaleFor(canvas.width(), canvas.height());
  const Spacing sp(s);
  Frame f;
  f.scale = s;
  f.x.lo = xr.lo, f.x.hi = xr.hi;
  f.y.lo = yr.lo, f.y.hi = yr.hi, f.y.log = log_y;

  int top = sp.margin;
  int title_scale = 2 * s;
  std::string title = text.title;
  if (!title.empty()) {
    if (TextWidth(title, title_scale) > canvas.width() - 2 * sp.margin) title_scale = s;
    title = FitText(title, title_scale, canvas.width() - 2 * sp.margin);
    canvas.Text((canvas.width() - TextWidth(title, title_scale)) / 2, top, title, title_scale, kText);
    top += TextHeight(title_scale) + 4 * s;
  }
  rows->y_label_top = top;
  top += text.y_label.empty() ? CapHeight(s) / 2 + 2 * s : TextHeight(s) + 5 * s;

  int bottom = canvas.height() - sp.margin;
  rows->x_label_top = bottom - TextHeight(s);
  if (!text.x_label.empty()) bottom = rows->x_label_top - 4 * s;
  bottom -= CapHeight(s) + sp.gap + sp.tick_len;

  const int plot_height = std::max(1, bottom - top);
  if (log_y) {
    SetLogTicks(f.y);
  } else {
    SetLinearTicks(f.y, std::clamp(plot_height / (45 * s), 2, 10));
  }
  int y_label_width = 0;
  for (const auto& l : f.y.labels) y_label_width = std::max(y_label_width, TextWidth(l, s));
  const int left = sp.margin + y_label_width + sp.gap + sp.tick_len;
  const int right = canvas.width() - sp.margin - 2 * font::kCellWidth * s;
  f.area = {left, top, std::max(left + 1, right), std::max(top + 1, bottom)};
  const int plot_width = f.area.right - f.area.left;

  for (int max_ticks = std::clamp(plot_width / (80 * s), 2, 10);; --max_ticks) {
    SetLinearTicks(f.x, max_ticks);
    int widest = 0;
    for (const auto& l : f.x.labels) widest = std::max(widest, TextWidth(l, s));
    const double spacing = f.x.ticks.size() < 2 ? 1e9 : f.X(f.x.ticks[1]) - f.X(f.x.ticks[0]);
    if (spacing >= widest + 8 * s || max_ticks <= 1) break;
  }
  return f;
}

// Grid, then the frame border just outside the plot area, ticks and their labels, then the axis
// labels.
void DrawFrame(Canvas& canvas, const AxesText& text, const Frame& f, const LabelRows& rows) {
  const int s = f.scale;
  const Spacing sp(s);
  const int tick_len = sp.tick_len, gap = sp.gap;
  const PlotArea& a = f.area;
  for (double v : f.x.ticks) {
    const int px = static_cast<int>(std::floor(f.X(v)));
    if (px > a.left && px < a.right - 1) canvas.Fill(px, a.top, px + 1, a.bottom, kGrid);
  }
  for (double v : f.y.ticks) {
    const int py = static_cast<int>(std::floor(f.Y(v)));
    if (py > a.top && py < a.bottom - 1) canvas.Fill(a.left, py, a.right, py + 1, kGrid);
  }
  canvas.Rect(a.left - 1, a.top - 1, a.right + 1, a.bottom + 1, kFrame);
  for (size_t i = 0; i < f.x.ticks.size(); ++i) {
    const int px = std::clamp(static_cast<int>(std::floor(f.X(f.x.ticks[i]))), a.left - 1, a.right);
    canvas.Fill(px, a.bottom + 1, px + 1, a.bottom + 1 + tick_len, kFrame);
    const std::string& l = f.x.labels[i];
    const int lx = std::clamp(px - TextWidth(l, s) / 2, 0, std::max(0, canvas.width() - TextWidth(l, s)));
    canvas.Text(lx, a.bottom + 1 + tick_len + gap, l, s, kTickText);
  }
  for (size_t i = 0; i < f.y.ticks.size(); ++i) {
    const int py = std::clamp(static_cast<int>(std::floor(f.Y(f.y.ticks[i]))), a.top - 1, a.bottom);
    canvas.Fill(a.left - 1 - tick_len, py, a.left - 1, py + 1, kFrame);
    const std::string& l = f.y.labels[i];
    canvas.Text(a.left - 1 - tick_len - gap - TextWidth(l, s), py - CapHeight(s) / 2, l, s, kTickText);
  }
  for (double v : f.y.minor_ticks) {
    const int py = static_cast<int>(std::floor(f.Y(v)));
    canvas.Fill(a.left - 1 - tick_len / 2, py, a.left - 1, py + 1, kFrame);
  }
  if (!text.y_label.empty()) {
    canvas.Text(sp.margin, rows.y_label_top, FitText(text.y_label, s, canvas.width() - 2 * sp.margin), s, kText);
  }
  if (!text.x_label.empty()) {
    const std::string l = FitText(text.x_label, s, canvas.width() - 2 * sp.margin);
    const int lx = std::clamp(a.left + (a.right - a.left - TextWidth(l, s)) / 2, 0,
                              std::max(0, canvas.width() - TextWidth(l, s)));
    canvas.Text(lx, rows.x_label_top, l, s, kText);
  }
}

}  // namespace

// Lays out the frame (margins from the text), draws title, labels, grid, ticks and the frame
// border, and returns the mapping for the data.
Frame DrawAxes(Canvas& canvas, const AxesText& text, Range xr, Range yr, bool log_y) {
  LabelRows rows;
  const Frame f = LayOutFrame(canvas, text, xr, yr, log_y, &rows);
  DrawFrame(canvas, text, f, rows);
  return f;
}

// Dashed grey lines across the plot area at the markers inside the axis range.
void DrawMarkers(Canvas& canvas, const Frame& f, const std::vector<double>& vertical,
                 const std::vector<double>& horizontal) {
  Mask mask(f.area, f.scale);
  const double hw = 0.6 * f.scale;
  for (double v : vertical) {
    if (!std::isfinite(v) || v < f.x.lo || v > f.x.hi) continue;
    const double px = std::floor(f.X(v)) + 0.5;
    double phase = 0;
    mask.DashedSegment(px, f.area.top, px, f.area.bottom, hw, &phase);
  }
  for (double v : horizontal) {
    if (!std::isfinite(v) || (f.y.log && v <= 0) || v < f.y.lo || v > f.y.hi) continue;
    const double py = std::floor(f.Y(v)) + 0.5;
    double phase = 0;
    mask.DashedSegment(f.area.left, py, f.area.right, py, hw, &phase);
  }
  mask.CompositeOnto(canvas, kMarkerLine);
}

void CheckSize(int width, int height, const std::string& what) {
  if (width < kMinSize || height < kMinSize || width > 16384 || height > 16384) {
    throw std::runtime_error(what + ": image size " + std::to_string(width) + "x" + std::to_string(height) +
                             " is outside 64..16384");
  }
}

}  // namespace trajcast::plot::internal
