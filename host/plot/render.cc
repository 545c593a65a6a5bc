// Chart and histogram rendering into an RGB raster.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "host/plot/font.h"
#include "host/plot/plot.h"
#include "host/plot/axes.h"
#include "host/plot/canvas.h"

namespace trajcast::plot {
namespace {

using namespace internal;  // canvas.h, axes.h

// ============================== series ==============================

struct Point {
  double x, y;
  bool valid;
};

// Canvas positions of a series; invalid where the data is NaN/infinite, non-positive on a log
// axis, or so far off that the position overflows.
std::vector<Point> MapSeries(const Series& series, const Frame& f) {
  std::vector<Point> out(series.x.size());
  for (size_t i = 0; i < series.x.size(); ++i) {
    const double x = series.x[i], y = series.y[i];
    bool ok = std::isfinite(x) && std::isfinite(y) && (!f.y.log || y > 0);
    const double px = ok ? f.X(x) : 0, py = ok ? f.Y(y) : 0;
    ok = ok && std::isfinite(px) && std::isfinite(py);
    out[i] = {px, py, ok};
  }
  return out;
}

void DrawSeries(Canvas& canvas, const Frame& f, const std::vector<Point>& pts, Style style, Color color) {
  Mask mask(f.area, f.scale);
  const double hw = kLineHalfWidth * f.scale;
  const bool lines = style != Style::kPoints;
  const bool points = style == Style::kPoints || style == Style::kLinePoints;
  double phase = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    if (!pts[i].valid) {
      phase = 0;
      continue;
    }
    const bool prev = i > 0 && pts[i - 1].valid, next = i + 1 < pts.size() && pts[i + 1].valid;
    if (lines && next) {
      if (style == Style::kDashed) {
        mask.DashedSegment(pts[i].x, pts[i].y, pts[i + 1].x, pts[i + 1].y, hw, &phase);
      } else {
        mask.Segment(pts[i].x, pts[i].y, pts[i + 1].x, pts[i + 1].y, hw);
      }
    }
    if (points) {
      mask.Disc(pts[i].x, pts[i].y, kPointRadius * f.scale);
    } else if (!prev && !next) {  // an isolated point of a line would vanish: give it a dot
      mask.Disc(pts[i].x, pts[i].y, kIsolatedRadius * f.scale);
    }
  }
  mask.CompositeOnto(canvas, color);
}

struct LegendEntry {
  std::string label;
  Color color;
  Style style;
};

// How much drawn data (series and markers: anything but background and grid) lies under a
// candidate legend rectangle.
int Overlap(const Image& image, const PlotArea& r) {
  int n = 0;
  for (int y = std::max(r.top, 0); y < std::min(r.bottom, image.height); ++y) {
    for (int x = std::max(r.left, 0); x < std::min(r.right, image.width); ++x) {
      const Color c = image.At(x, y);
      n += c != kBackground && c != kGrid;
    }
  }
  return n;
}

void DrawLegend(Canvas& canvas, const Frame& f, const std::vector<LegendEntry>& entries) {
  if (entries.empty()) return;
  const int s = f.scale;
  const double hw = kLineHalfWidth * s;
  const int pad = 6 * s, sample = 26 * s, row = font::kCellHeight * s + 5 * s, inset = 8 * s;
  const PlotArea& a = f.area;
  const int max_text = std::max(font::kCellWidth * s * 4, (a.right - a.left) / 2 - sample - 3 * pad);
  std::vector<std::string> labels;
  int text_width = 0;
  for (const auto& e : entries) {
    labels.push_back(FitText(e.label, s, max_text));
    text_width = std::max(text_width, TextWidth(labels.back(), s));
  }
  const int w = pad + sample + pad + text_width + pad;
  const int h = pad + static_cast<int>(entries.size()) * row - 5 * s + pad;
  // Candidates in order of preference: top-right, top-left, bottom-right, bottom-left.
  const PlotArea candidates[4] = {
      {a.right - inset - w, a.top + inset, a.right - inset, a.top + inset + h},
      {a.left + inset, a.top + inset, a.left + inset + w, a.top + inset + h},
      {a.right - inset - w, a.bottom - inset - h, a.right - inset, a.bottom - inset},
      {a.left + inset, a.bottom - inset - h, a.left + inset + w, a.bottom - inset},
  };
  PlotArea box = candidates[0];
  int best = std::numeric_limits<int>::max();
  for (const auto& c : candidates) {
    const int n = Overlap(canvas.image(), c);
    if (n < best) best = n, box = c;
  }
  canvas.Fill(box.left, box.top, box.right, box.bottom, kBackground);
  canvas.Rect(box.left, box.top, box.right, box.bottom, kLegendBorder);
  for (size_t i = 0; i < entries.size(); ++i) {
    const int ty = box.top + pad + static_cast<int>(i) * row;
    const double cy = ty + CapHeight(s) / 2.0;
    const double x0 = box.left + pad, x1 = box.left + pad + sample;
    Mask one(box, s);
    const Style st = entries[i].style;
    if (st == Style::kDashed) {
      double phase = 0;
      one.DashedSegment(x0, cy, x1, cy, hw, &phase);
    } else if (st != Style::kPoints) {
      one.Segment(x0, cy, x1, cy, hw);
    }
    if (st == Style::kPoints || st == Style::kLinePoints) one.Disc((x0 + x1) / 2, cy, kPointRadius * s);
    one.CompositeOnto(canvas, entries[i].color);
    canvas.Text(box.left + pad + sample + pad, ty, labels[i], s, kText);
  }
}

}  // namespace

// ============================== public ==============================

Color PaletteColor(std::size_t index) { return kPalette[index % kPaletteSize]; }

Image RenderChart(const Chart& chart, int width, int height, PlotArea* plot_area) {
  CheckSize(width, height, "chart '" + chart.title + "'");
  for (const auto& s : chart.series) {
    if (s.x.size() != s.y.size()) {
      throw ChartError(chart.title, "series '" + s.label + "' has " + std::to_string(s.x.size()) + " x but " +
                                        std::to_string(s.y.size()) + " y values");
    }
  }
  std::vector<double> xs, ys;
  for (const auto& s : chart.series) {
    for (size_t i = 0; i < s.x.size(); ++i) {
      const double x = s.x[i], y = s.y[i];
      if (!std::isfinite(x) || !std::isfinite(y) || (chart.log_y && y <= 0)) continue;
      xs.push_back(x);
      const bool in_x = (!chart.x_min || x >= *chart.x_min) && (!chart.x_max || x <= *chart.x_max);
      if (in_x) ys.push_back(y);
    }
  }
  for (double v : chart.vertical_markers) {
    if (std::isfinite(v)) xs.push_back(v);
  }
  for (double v : chart.horizontal_markers) {
    if (std::isfinite(v) && (!chart.log_y || v > 0)) ys.push_back(v);
  }
  const Range xr = FitRange(xs, chart.x_min, chart.x_max, 0.02, false, chart.title, "x");
  const Range yr = FitRange(ys, chart.y_min, chart.y_max, 0.05, chart.log_y, chart.title, "y");

  Canvas canvas(width, height);
  const Frame f = DrawAxes(canvas, {chart.title, chart.x_label, chart.y_label}, xr, yr, chart.log_y);
  DrawMarkers(canvas, f, chart.vertical_markers, chart.horizontal_markers);
  std::vector<LegendEntry> legend;
  for (size_t i = 0; i < chart.series.size(); ++i) {
    const Series& s = chart.series[i];
    const Color c = s.color.value_or(PaletteColor(i));
    DrawSeries(canvas, f, MapSeries(s, f), s.style, c);
    if (!s.label.empty()) legend.push_back({s.label, c, s.style});
  }
  DrawLegend(canvas, f, legend);
  if (plot_area) *plot_area = f.area;
  return canvas.Take();
}

Image RenderHistogram(const Histogram& h, int width, int height, PlotArea* plot_area) {
  CheckSize(width, height, "histogram '" + h.title + "'");
  if (h.counts.empty() || h.bin_edges.size() != h.counts.size() + 1) {
    throw ChartError(h.title, "histogram needs bin_edges.size() == counts.size() + 1 >= 2 (got " +
                                  std::to_string(h.bin_edges.size()) + " edges, " +
                                  std::to_string(h.counts.size()) + " counts)");
  }
  for (size_t i = 0; i < h.bin_edges.size(); ++i) {
    if (!std::isfinite(h.bin_edges[i]) || (i > 0 && !(h.bin_edges[i] > h.bin_edges[i - 1]))) {
      throw ChartError(h.title, "histogram bin_edges must be finite and increasing");
    }
  }
  double max_count = 0, min_positive = std::numeric_limits<double>::infinity();
  for (double c : h.counts) {
    if (!std::isfinite(c) || c < 0) throw ChartError(h.title, "histogram counts must be finite and >= 0");
    max_count = std::max(max_count, c);
    if (c > 0) min_positive = std::min(min_positive, c);
  }
  std::vector<double> xs = {h.bin_edges.front(), h.bin_edges.back()};
  for (double v : h.vertical_markers) {
    if (std::isfinite(v)) xs.push_back(v);
  }
  const Range xr = FitRange(xs, std::nullopt, std::nullopt, 0.02, false, h.title, "x");
  Range yr{0.0, max_count > 0 ? max_count * 1.05 : 1.0};
  if (h.log_y) {
    // Bars grow from below the smallest count, so a bin of 1 is still visible.
    const double lo =
        std::isfinite(min_positive) ? std::pow(10.0, std::floor(std::log10(min_positive) - 1e-9)) : 1.0;
    const double base = lo >= min_positive ? lo / 2 : lo;
    yr = {base, std::max(max_count, base * 10) * 1.3};
  }
  Canvas canvas(width, height);
  const Frame f = DrawAxes(canvas, {h.title, h.x_label, h.y_label}, xr, yr, h.log_y);
  const Color color = h.color.value_or(PaletteColor(0));
  const Color outline{static_cast<uint8_t>(color.r * 0.6), static_cast<uint8_t>(color.g * 0.6),
                      static_cast<uint8_t>(color.b * 0.6)};
  const PlotArea& a = f.area;
  for (size_t i = 0; i < h.counts.size(); ++i) {
    if (h.counts[i] <= 0) continue;
    const int x0 = std::max(a.left, static_cast<int>(std::lround(f.X(h.bin_edges[i]))));
    const int x1 = std::min(a.right, static_cast<int>(std::lround(f.X(h.bin_edges[i + 1]))));
    const int y0 = std::max(a.top, static_cast<int>(std::lround(f.Y(std::min(h.counts[i], yr.hi)))));
    if (x1 <= x0 || y0 >= a.bottom) continue;
    canvas.Fill(x0, y0, x1, a.bottom, color);
    if (x1 - x0 >= 5) canvas.Rect(x0, y0, x1, a.bottom + 1, outline);  // separates adjacent bars
  }
  DrawMarkers(canvas, f, h.vertical_markers, {});
  if (plot_area) *plot_area = f.area;
  return canvas.Take();
}

Histogram BinSamples(const std::vector<double>& samples, int bins, std::optional<double> lo,
                     std::optional<double> hi) {
  if (bins < 1) throw std::runtime_error("BinSamples: bins must be >= 1, got " + std::to_string(bins));
  double data_lo = std::numeric_limits<double>::infinity(), data_hi = -data_lo;
  for (double v : samples) {
    if (std::isfinite(v)) data_lo = std::min(data_lo, v), data_hi = std::max(data_hi, v);
  }
  double l = lo.value_or(std::isfinite(data_lo) ? data_lo : 0.0);
  double u = hi.value_or(std::isfinite(data_hi) ? data_hi : 1.0);
  if (!std::isfinite(l) || !std::isfinite(u)) throw std::runtime_error("BinSamples: range is not finite");
  if (lo && hi && !(l < u)) throw std::runtime_error("BinSamples: lo must be below hi");
  if (!(l < u)) {  // all samples equal: one unit-wide (or 10 %) range around them
    const double half = l == 0.0 ? 0.5 : 0.05 * std::fabs(l);
    if (!lo) l -= half;
    if (!hi) u += half;
    if (!(l < u)) u = l + 2 * half;
  }
  Histogram h;
  h.counts.assign(static_cast<size_t>(bins), 0.0);
  for (int i = 0; i <= bins; ++i) h.bin_edges.push_back(l + (u - l) * i / bins);
  h.bin_edges.back() = u;
  for (double v : samples) {
    if (!std::isfinite(v) || v < l || v > u) continue;
    const int b = std::min(bins - 1, static_cast<int>((v - l) / (u - l) * bins));
    h.counts[static_cast<size_t>(b)] += 1.0;
  }
  return h;
}

}  // namespace trajcast::plot
