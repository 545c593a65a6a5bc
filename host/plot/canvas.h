// Internal to trajcast_host's charts: colours and sizes, the RGB canvas, text measurement and the
// anti-aliased coverage mask (render.cc and axes.cc draw with them).
#ifndef TRAJCAST_HOST_PLOT_CANVAS_H_
#define TRAJCAST_HOST_PLOT_CANVAS_H_

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "host/plot/font.h"
#include "host/plot/plot.h"

namespace trajcast::plot::internal {

// ============================== colours and sizes ==============================

inline constexpr Color kBackground{255, 255, 255};
inline constexpr Color kText{20, 20, 20};
inline constexpr Color kTickText{55, 55, 55};
inline constexpr Color kGrid{226, 226, 226};
inline constexpr Color kFrame{70, 70, 70};
inline constexpr Color kMarkerLine{110, 110, 110};
inline constexpr Color kLegendBorder{170, 170, 170};

inline constexpr std::array<Color, kPaletteSize> kPalette = {{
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
inline constexpr double kLineHalfWidth = 1.1;  // lines are 2.2 px wide, anti-aliased
inline constexpr double kPointRadius = 3.0;
inline constexpr double kIsolatedRadius = 2.2;
inline constexpr double kDashOn = 9.0, kDashOff = 6.0;
inline constexpr int kMinSize = 64;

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

inline int TextWidth(const std::string& s, int scale) {
  return s.empty() ? 0 : static_cast<int>(s.size()) * font::kCellWidth * scale - scale;
}
inline int CapHeight(int scale) { return 7 * scale; }
inline int TextHeight(int scale) { return font::kGlyphRows * scale; }

// Cuts s to at most max_width pixels, ending in "..." when cut.
inline std::string FitText(const std::string& s, int scale, int max_width) {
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

}  // namespace trajcast::plot::internal

#endif  // TRAJCAST_HOST_PLOT_CANVAS_H_
