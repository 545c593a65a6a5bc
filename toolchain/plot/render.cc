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

#include "toolchain/plot/font.h"
#include "toolchain/plot/plot.h"
#include "toolchain/plot/plot_internal.h"

namespace trajcast::plot {
namespace {

// ============================== colours and sizes ==============================

constexpr Color kBackground{255, 255, 255};
constexpr Color kText{20, 20, 20};
constexpr Color kTickText{55, 55, 55};
constexpr Color kGrid{226, 226, 226};
constexpr Color kFrame{70, 70, 70};
constexpr Color kMarkerLine{110, 110, 110};
constexpr Color kLegendBorder{170, 170, 170};

constexpr std::array<Color, kPaletteSize> kPalette = {{
    {0, 114, 178},    // blue
    {230, 159, 0},    // orange
    {0, 158, 115},    // bluish green
    {213, 94, 0},     // vermillion
    {204, 121, 167},  // reddish purple
    {86, 180, 233},   // sky blue
    {0, 0, 0},        // black
    {240, 228, 66},   // yellow
}};

// At text scale 1; all scale with the text on large images.
constexpr double kLineHalfWidth = 1.1;  // lines are 2.2 px wide, anti-aliased
constexpr double kPointRadius = 3.0;
constexpr double kIsolatedRadius = 2.2;
constexpr double kDashOn = 9.0, kDashOff = 6.0;
constexpr int kMinSize = 64;

// ============================== raster ==============================

class Canvas {
 public:
  Canvas(int width, int height) {
    image_.width = width;
    image_.height = height;
    image_.rgb.assign(3 * static_cast<size_t>(width) * static_cast<size_t>(height), 255);
  }
  int width() const { return image_.width; }
  int height() const { return image_.height; }
  const Image& image() const { return image_; }
  Image Take() { return std::move(image_); }

  void Blend(int x, int y, Color c, double alpha) {
    if (x < 0 || y < 0 || x >= image_.width || y >= image_.height || !(alpha > 0.0)) return;
    uint8_t* p =
        &image_
             .rgb[3 * (static_cast<size_t>(y) * static_cast<size_t>(image_.width) + static_cast<size_t>(x))];
    if (alpha >= 1.0) {
      p[0] = c.r, p[1] = c.g, p[2] = c.b;
      return;
    }
    const uint8_t src[3] = {c.r, c.g, c.b};
    for (int k = 0; k < 3; ++k) {
      p[k] = static_cast<uint8_t>(std::lround(p[k] * (1.0 - alpha) + src[k] * alpha));
    }
  }
  void Set(int x, int y, Color c) { Blend(x, y, c, 1.0); }

  // Half-open [x0, x1) x [y0, y1), clipped to the image.
  void Fill(int x0, int y0, int x1, int y1, Color c) {
    x0 = std::max(x0, 0), y0 = std::max(y0, 0);
    x1 = std::min(x1, image_.width), y1 = std::min(y1, image_.height);
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) Set(x, y, c);
    }
  }
  void Rect(int x0, int y0, int x1, int y1, Color c) {  // 1-px outline of [x0, x1) x [y0, y1)
    Fill(x0, y0, x1, y0 + 1, c);
    Fill(x0, y1 - 1, x1, y1, c);
    Fill(x0, y0, x0 + 1, y1, c);
    Fill(x1 - 1, y0, x1, y1, c);
  }

  // Top-left of the glyph cell at (x, y); each font pixel becomes scale x scale.
  void Text(int x, int y, const std::string& s, int scale, Color c) {
    for (char ch : s) {
      const uint8_t* glyph = font::Glyph(ch);
      for (int row = 0; row < font::kGlyphRows; ++row) {
        for (int col = 0; col < font::kGlyphWidth; ++col) {
          if (glyph[row] & (1u << (font::kGlyphWidth - 1 - col))) {
            Fill(x + col * scale, y + row * scale, x + (col + 1) * scale, y + (row + 1) * scale, c);
          }
        }
      }
      x += font::kCellWidth * scale;
    }
  }

 private:
  Image image_;
};

int TextWidth(const std::string& s, int scale) {
  return s.empty() ? 0 : static_cast<int>(s.size()) * font::kCellWidth * scale - scale;
}
int CapHeight(int scale) { return 7 * scale; }
int TextHeight(int scale) { return font::kGlyphRows * scale; }

// Cuts s to at most max_width pixels, ending in "..." when cut.
std::string FitText(const std::string& s, int scale, int max_width) {
  if (TextWidth(s, scale) <= max_width) return s;
  const int chars = max_width / (font::kCellWidth * scale);
  if (chars <= 3) return s.substr(0, static_cast<size_t>(std::max(chars, 0)));
  return s.substr(0, static_cast<size_t>(chars - 3)) + "...";
}

// Coverage of one shape (a series, a marker line) over a rectangle, composited once so that
// overlapping segments of one polyline do not darken their joints.
class Mask {
 public:
  Mask(PlotArea area, double dash_scale)
      : area_(area),
        dash_on_(kDashOn * dash_scale),
        dash_off_(kDashOff * dash_scale),
        width_(std::max(0, area.right - area.left)),
        height_(std::max(0, area.bottom - area.top)),
        coverage_(static_cast<size_t>(width_) * static_cast<size_t>(height_), 0.0f) {}

  // A round-capped segment of half-width hw between canvas points (continuous coordinates: pixel
  // (i, j) is the square [i, i+1) x [j, j+1)).
  void Segment(double ax, double ay, double bx, double by, double hw) {
    const double pad = hw + 2.0;
    if (!ClipSegment(area_.left - pad, area_.top - pad, area_.right + pad, area_.bottom + pad, ax, ay, bx,
                     by)) {
      return;
    }
    const double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
    const int x0 = std::max(area_.left, static_cast<int>(std::floor(std::min(ax, bx) - hw - 1)));
    const int x1 = std::min(area_.right, static_cast<int>(std::ceil(std::max(ax, bx) + hw + 1)));
    const int y0 = std::max(area_.top, static_cast<int>(std::floor(std::min(ay, by) - hw - 1)));
    const int y1 = std::min(area_.bottom, static_cast<int>(std::ceil(std::max(ay, by) + hw + 1)));
    const double len = std::sqrt(len2);
    for (int y = y0; y < y1; ++y) {
      // Only pixel centres within hw + 0.5 of the line can be covered: on this row that is
      // |x + 0.5 - xc| <= half, a few pixels for steep segments instead of the bounding box.
      int row_x0 = x0, row_x1 = x1;
      if (std::fabs(dy) > 1e-6) {
        const double xc = ax + (y + 0.5 - ay) * dx / dy;
        const double half = (hw + 0.5) * len / std::fabs(dy);
        const double lo = static_cast<double>(x0), hi = static_cast<double>(x1);
        row_x0 = static_cast<int>(std::floor(std::clamp(xc - half - 0.5, lo, hi)));
        row_x1 = static_cast<int>(std::floor(std::clamp(xc + half - 0.5, lo, hi))) + 1;
        row_x1 = std::min(row_x1, x1);
      }
      for (int x = row_x0; x < row_x1; ++x) {
        const double px = x + 0.5 - ax, py = y + 0.5 - ay;
        const double t = len2 > 0 ? std::clamp((px * dx + py * dy) / len2, 0.0, 1.0) : 0.0;
        const double ex = px - t * dx, ey = py - t * dy;
        Cover(x, y, hw + 0.5 - std::sqrt(ex * ex + ey * ey));
      }
    }
  }

  void Disc(double cx, double cy, double r) {
    const int x0 = std::max(area_.left, static_cast<int>(std::floor(cx - r - 1)));
    const int x1 = std::min(area_.right, static_cast<int>(std::ceil(cx + r + 1)));
    const int y0 = std::max(area_.top, static_cast<int>(std::floor(cy - r - 1)));
    const int y1 = std::min(area_.bottom, static_cast<int>(std::ceil(cy + r + 1)));
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) Cover(x, y, r + 0.5 - std::hypot(x + 0.5 - cx, y + 0.5 - cy));
    }
  }

  // A dashed polyline piece: the dash phase carries over from segment to segment in *phase.
  void DashedSegment(double ax, double ay, double bx, double by, double hw, double* phase) {
    const double length = std::hypot(bx - ax, by - ay);
    if (!(length > 0)) return;
    const double period = dash_on_ + dash_off_;
    // Only the visible part is walked, so a segment to a far-off point costs no more than one
    // across the plot.
    double cax = ax, cay = ay, cbx = bx, cby = by;
    const double pad = hw + 2.0;
    if (ClipSegment(area_.left - pad, area_.top - pad, area_.right + pad, area_.bottom + pad, cax, cay, cbx,
                    cby)) {
      const double s0 = std::hypot(cax - ax, cay - ay), s1 = std::hypot(cbx - ax, cby - ay);
      double k = std::floor((*phase + s0) / period);
      for (; k * period - *phase < s1; k += 1.0) {
        const double on0 = std::max(s0, k * period - *phase);
        const double on1 = std::min(s1, k * period + dash_on_ - *phase);
        if (on1 > on0) {
          const double t0 = on0 / length, t1 = on1 / length;
          Segment(ax + t0 * (bx - ax), ay + t0 * (by - ay), ax + t1 * (bx - ax), ay + t1 * (by - ay), hw);
        }
      }
    }
    *phase = std::fmod(*phase + length, period);
  }

  void CompositeOnto(Canvas& canvas, Color c) const {
    for (int y = 0; y < height_; ++y) {
      for (int x = 0; x < width_; ++x) {
        const float a =
            coverage_[static_cast<size_t>(y) * static_cast<size_t>(width_) + static_cast<size_t>(x)];
        if (a > 0.0f) canvas.Blend(area_.left + x, area_.top + y, c, a);
      }
    }
  }

 private:
  void Cover(int x, int y, double amount) {
    if (amount <= 0.0) return;
    float& a = coverage_[static_cast<size_t>(y - area_.top) * static_cast<size_t>(width_) +
                         static_cast<size_t>(x - area_.left)];
    a = std::max(a, static_cast<float>(std::min(amount, 1.0)));
  }

  // Liang-Barsky: clips the segment to the rectangle in place; false if nothing is left.
  static bool ClipSegment(double xmin, double ymin, double xmax, double ymax, double& ax, double& ay,
                          double& bx, double& by) {
    const double dx = bx - ax, dy = by - ay;
    double t0 = 0.0, t1 = 1.0;
    const double p[4] = {-dx, dx, -dy, dy};
    const double q[4] = {ax - xmin, xmax - ax, ay - ymin, ymax - ay};
    for (int i = 0; i < 4; ++i) {
      if (p[i] == 0.0) {
        if (q[i] < 0.0) return false;
        continue;
      }
      const double r = q[i] / p[i];
      if (p[i] < 0.0) {
        if (r > t1) return false;
        t0 = std::max(t0, r);
      } else {
        if (r < t0) return false;
        t1 = std::min(t1, r);
      }
    }
    const double nax = ax + t0 * dx, nay = ay + t0 * dy;
    bx = ax + t1 * dx, by = ay + t1 * dy;
    ax = nax, ay = nay;
    return true;
  }

  PlotArea area_;
  double dash_on_, dash_off_;
  int width_, height_;
  std::vector<float> coverage_;
};

// ============================== axes ==============================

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
  axis.labels = internal::FormatAxisTicks(axis.ticks, t.step, false);
}

void SetLogTicks(Axis& axis) {
  axis.ticks = LogTicks(axis.lo, axis.hi);
  axis.labels = internal::FormatAxisTicks(axis.ticks, 0.0, true);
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

struct AxesText {
  std::string title, x_label, y_label;
};

int TextScaleFor(int width, int height) { return (width >= 1600 && height >= 1000) ? 2 : 1; }

// Lays out the frame (margins from the text), draws title, labels, grid, ticks and the frame
// border, and returns the mapping for the data.
Frame DrawAxes(Canvas& canvas, const AxesText& text, Range xr, Range yr, bool log_y) {
  const int s = TextScaleFor(canvas.width(), canvas.height());
  const int margin = 10 * s, tick_len = 4 * s, gap = 3 * s;
  Frame f;
  f.scale = s;
  f.x.lo = xr.lo, f.x.hi = xr.hi;
  f.y.lo = yr.lo, f.y.hi = yr.hi, f.y.log = log_y;

  int top = margin;
  int title_scale = 2 * s;
  std::string title = text.title;
  if (!title.empty()) {
    if (TextWidth(title, title_scale) > canvas.width() - 2 * margin) title_scale = s;
    title = FitText(title, title_scale, canvas.width() - 2 * margin);
    canvas.Text((canvas.width() - TextWidth(title, title_scale)) / 2, top, title, title_scale, kText);
    top += TextHeight(title_scale) + 4 * s;
  }
  const int y_label_top = top;
  top += text.y_label.empty() ? CapHeight(s) / 2 + 2 * s : TextHeight(s) + 5 * s;

  int bottom = canvas.height() - margin;
  const int x_label_top = bottom - TextHeight(s);
  if (!text.x_label.empty()) bottom = x_label_top - 4 * s;
  bottom -= CapHeight(s) + gap + tick_len;

  // y ticks first: their labels set the left margin.
  const int plot_height = std::max(1, bottom - top);
  if (log_y) {
    SetLogTicks(f.y);
  } else {
    SetLinearTicks(f.y, std::clamp(plot_height / (45 * s), 2, 10));
  }
  int y_label_width = 0;
  for (const auto& l : f.y.labels) y_label_width = std::max(y_label_width, TextWidth(l, s));
  const int left = margin + y_label_width + gap + tick_len;
  const int right = canvas.width() - margin - 2 * font::kCellWidth * s;
  f.area = {left, top, std::max(left + 1, right), std::max(top + 1, bottom)};
  const int plot_width = f.area.right - f.area.left;

  // x ticks: as many as fit without the labels touching.
  for (int max_ticks = std::clamp(plot_width / (80 * s), 2, 10);; --max_ticks) {
    SetLinearTicks(f.x, max_ticks);
    int widest = 0;
    for (const auto& l : f.x.labels) widest = std::max(widest, TextWidth(l, s));
    const double spacing = f.x.ticks.size() < 2 ? 1e9 : f.X(f.x.ticks[1]) - f.X(f.x.ticks[0]);
    if (spacing >= widest + 8 * s || max_ticks <= 1) break;
  }

  // Grid, then frame border just outside the plot area, ticks and their labels.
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
    canvas.Text(margin, y_label_top, FitText(text.y_label, s, canvas.width() - 2 * margin), s, kText);
  }
  if (!text.x_label.empty()) {
    const std::string l = FitText(text.x_label, s, canvas.width() - 2 * margin);
    const int lx = std::clamp(a.left + (a.right - a.left - TextWidth(l, s)) / 2, 0,
                              std::max(0, canvas.width() - TextWidth(l, s)));
    canvas.Text(lx, x_label_top, l, s, kText);
  }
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
