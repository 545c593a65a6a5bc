#include <doctest/doctest.h>
#include <png.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "host/plot/plot.h"

namespace trajcast::plot {
namespace {
namespace fs = std::filesystem;

constexpr Color kWhite{255, 255, 255};

// A fresh directory per test case, removed afterwards.
class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ = fs::temp_directory_path() /
            ("trajcast_plot_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string File(const std::string& name) const { return (path_ / name).string(); }
  std::vector<std::string> Entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(path_)) names.push_back(e.path().filename().string());
    return names;
  }

 private:
  fs::path path_;
};

// Decodes a PNG file with libpng into 8-bit RGB.
Image ReadPng(const std::string& path) {
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  REQUIRE_MESSAGE(png_image_begin_read_from_file(&png, path.c_str()) != 0, png.message);
  png.format = PNG_FORMAT_RGB;
  Image image;
  image.width = static_cast<int>(png.width);
  image.height = static_cast<int>(png.height);
  image.rgb.resize(PNG_IMAGE_SIZE(png));
  REQUIRE_MESSAGE(png_image_finish_read(&png, nullptr, image.rgb.data(), 0, nullptr) != 0, png.message);
  return image;
}

bool Inside(const PlotArea& a, int x, int y) {
  return x >= a.left && x < a.right && y >= a.top && y < a.bottom;
}

// Pixels of colour c inside and outside the plot area.
struct ColorCount {
  int inside = 0, outside = 0;
};
ColorCount Count(const Image& image, const PlotArea& a, Color c) {
  ColorCount n;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      if (image.At(x, y) == c) (Inside(a, x, y) ? n.inside : n.outside)++;
    }
  }
  return n;
}

// Canvas column/row of a data point when the axes are fixed to [x0, x1] x [y0, y1].
int Column(const PlotArea& a, double x, double x0, double x1) {
  return a.left + static_cast<int>((x - x0) / (x1 - x0) * (a.right - a.left));
}
int Row(const PlotArea& a, double t) {  // t = 0 at the bottom of the plot area, 1 at the top
  return a.bottom - 1 - static_cast<int>(t * (a.bottom - a.top - 1));
}

// True if colour c is within `radius` pixels of (x, y).
bool Near(const Image& image, int x, int y, Color c, int radius = 2) {
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      const int px = x + dx, py = y + dy;
      if (px >= 0 && py >= 0 && px < image.width && py < image.height && image.At(px, py) == c) return true;
    }
  }
  return false;
}

Chart SineChart() {
  Chart chart;
  chart.title = "Validation loss";
  chart.x_label = "epoch";
  chart.y_label = "loss (m^2)";
  Series a{"train", {}, {}};
  Series b{"validation", {}, {}};
  for (int i = 0; i <= 200; ++i) {
    a.x.push_back(i);
    a.y.push_back(1.0 + std::sin(i / 20.0));
    b.x.push_back(i);
    b.y.push_back(1.2 + 0.5 * std::cos(i / 15.0));
  }
  chart.series = {a, b};
  return chart;
}

TEST_SUITE("plot.chart") {
  TEST_CASE("a chart is written as a PNG of the requested size with the series inside the plot area") {
    TempDir dir;
    const std::string path = dir.File("chart.png");
    const Chart chart = SineChart();
    WriteChartPng(chart, path, 800, 500);
    const Image image = ReadPng(path);
    REQUIRE(image.width == 800);
    REQUIRE(image.height == 500);

    PlotArea area;
    const Image rendered = RenderChart(chart, 800, 500, &area);
    CHECK(rendered.rgb == image.rgb);  // the file holds exactly the rendered raster
    CHECK(area.left > 20);
    CHECK(area.right < 800);
    CHECK(area.top > 20);
    CHECK(area.bottom < 480);

    for (size_t i = 0; i < 2; ++i) {
      const ColorCount n = Count(image, area, PaletteColor(i));
      CAPTURE(i);
      CHECK(n.inside > 300);  // a 2-px line across the plot
      CHECK(n.outside == 0);
    }
    CHECK(PaletteColor(0) != PaletteColor(1));
    // Background: the image corners and most of the margins.
    CHECK(image.At(0, 0) == kWhite);
    CHECK(image.At(799, 499) == kWhite);
    CHECK(image.At(799, 0) == kWhite);
    CHECK(image.At(0, 499) == kWhite);
    // Text is drawn: the title row above the plot area holds dark pixels.
    int dark = 0;
    for (int y = 0; y < area.top; ++y) {
      for (int x = 0; x < image.width; ++x) dark += image.At(x, y).r < 100;
    }
    CHECK(dark > 50);
  }

  TEST_CASE("an explicit colour is used and data beyond the limits is clipped to the plot area") {
    Chart chart;
    chart.y_min = -1;
    chart.y_max = 1;
    const Color magenta{255, 0, 255};
    Series s{"wild", {0, 1, 2, 3, 4}, {0, 50, -50, 1e12, -0.5}, Style::kLinePoints, magenta};
    chart.series = {s};
    PlotArea area;
    const Image image = RenderChart(chart, 640, 420, &area);
    const ColorCount n = Count(image, area, magenta);
    CHECK(n.inside > 100);
    CHECK(n.outside == 0);
  }

  TEST_CASE("a NaN breaks the line and an infinite value is skipped") {
    Chart chart;
    chart.x_min = 0, chart.x_max = 10, chart.y_min = 0, chart.y_max = 2;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    Series s{"", {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10}, {1, 1, 1, 1, 1, nan, 1, 1, 1, 1, 1}};
    Series t{"", {0, 5, 10}, {0.5, std::numeric_limits<double>::infinity(), 0.5}};
    chart.series = {s, t};
    PlotArea area;
    const Image image = RenderChart(chart, 640, 420, &area);
    const Color c0 = PaletteColor(0), c1 = PaletteColor(1);
    const int mid = Row(area, 0.5), low = Row(area, 0.25);
    CHECK(Near(image, Column(area, 2.5, 0, 10), mid, c0));
    CHECK(Near(image, Column(area, 7.5, 0, 10), mid, c0));
    // Between x=4 and x=6 there is no line.
    CHECK_FALSE(Near(image, Column(area, 5.0, 0, 10), mid, c0, 3));
    // The second series has only its two ends; nothing joins them across the gap.
    CHECK_FALSE(Near(image, Column(area, 5.0, 0, 10), low, c1, 3));
  }

  TEST_CASE("a log axis draws a power law as a straight line and skips non-positive values") {
    Chart chart;
    chart.log_y = true;
    chart.x_min = 0, chart.x_max = 3, chart.y_min = 1, chart.y_max = 1000;
    Series s{"10^x", {}, {}};
    for (int i = 0; i <= 30; ++i) {
      s.x.push_back(i / 10.0);
      s.y.push_back(std::pow(10.0, i / 10.0));
    }
    s.x.push_back(3.1);  // non-positive values are gaps, not errors
    s.y.push_back(0.0);
    s.x.push_back(3.2);
    s.y.push_back(-5.0);
    chart.series = {s};
    PlotArea area;
    const Image image = RenderChart(chart, 640, 420, &area);
    const Color c = PaletteColor(0);
    for (double x : {0.5, 1.5, 2.5}) {
      CAPTURE(x);
      CHECK(Near(image, Column(area, x, 0, 3), Row(area, x / 3.0), c, 3));
    }
    // On a linear axis the midpoint would sit near the bottom instead.
    CHECK_FALSE(Near(image, Column(area, 1.5, 0, 3), Row(area, std::pow(10.0, 1.5) / 1000.0), c, 3));
  }

  TEST_CASE("a log axis fits to the positive data when limits are not given") {
    Chart chart;
    chart.log_y = true;
    chart.series = {Series{"loss", {0, 1, 2, 3}, {0.0, 1e-3, 1e-1, 10.0}}};
    PlotArea area;
    const Image image = RenderChart(chart, 640, 420, &area);
    CHECK(Count(image, area, PaletteColor(0)).inside > 100);
  }

  TEST_CASE("bad limits and mismatched series are rejected with the chart's title") {
    Chart chart;
    chart.title = "bad one";
    chart.series = {Series{"s", {0, 1}, {1}}};
    CHECK_THROWS_WITH_AS(RenderChart(chart, 640, 420), doctest::Contains("bad one"), std::runtime_error);
    chart.series = {Series{"s", {0, 1}, {1, 2}}};
    chart.y_min = 2, chart.y_max = 1;
    CHECK_THROWS_WITH_AS(RenderChart(chart, 640, 420), doctest::Contains("y_min"), std::runtime_error);
    chart.y_min = 0, chart.y_max = 10, chart.log_y = true;
    CHECK_THROWS_AS(RenderChart(chart, 640, 420), std::runtime_error);
    chart.log_y = false;
    CHECK_THROWS_AS(RenderChart(chart, 10, 10), std::runtime_error);
  }

  TEST_CASE("empty charts, single points and constant series still render") {
    PlotArea area;
    Chart empty;
    CHECK(RenderChart(empty, 320, 200, &area).width == 320);
    Chart one;
    one.series = {Series{"one", {3.0}, {7.0}}};
    const Image image = RenderChart(one, 320, 200, &area);
    CHECK(Count(image, area, PaletteColor(0)).inside > 0);  // an isolated point gets a dot
    Chart flat;
    flat.series = {Series{"flat", {0, 1, 2}, {5, 5, 5}}};
    CHECK(Count(RenderChart(flat, 320, 200, &area), area, PaletteColor(0)).inside > 100);
  }

  TEST_CASE("a dashed line has gaps and a marker line is drawn in grey") {
    Chart chart;
    chart.x_min = 0, chart.x_max = 10, chart.y_min = 0, chart.y_max = 2;
    chart.series = {Series{"dashed", {0, 10}, {1, 1}, Style::kDashed}};
    chart.vertical_markers = {5.0};
    PlotArea area;
    const Image image = RenderChart(chart, 640, 420, &area);
    const int row = Row(area, 0.5);
    int on = 0, off = 0;
    for (int x = area.left + 50; x < area.right - 50; ++x) (image.At(x, row) == PaletteColor(0) ? on : off)++;
    CHECK(on > 100);
    CHECK(off > 50);
    const int col = Column(area, 5.0, 0, 10);
    int grey = 0;
    for (int y = area.top; y < area.bottom; ++y) {
      const Color c = image.At(col, y);
      grey += c.r == c.g && c.g == c.b && c.r < 200;
    }
    CHECK(grey > 50);
  }

  TEST_CASE("the legend shows labelled series only") {
    PlotArea area;
    Chart chart;
    chart.series = {Series{"", {0, 1}, {0, 1}}};
    const Color border{170, 170, 170};
    CHECK(Count(RenderChart(chart, 640, 420, &area), area, border).inside == 0);
    chart.series[0].label = "labelled";
    CHECK(Count(RenderChart(chart, 640, 420, &area), area, border).inside > 40);
  }

  TEST_CASE("the legend moves to a corner free of data") {
    Chart chart;
    chart.series = {Series{"rising", {0, 1}, {0, 1}}};  // the diagonal runs into the top-right corner
    PlotArea area;
    const Image image = RenderChart(chart, 640, 420, &area);
    const Color border{170, 170, 170};
    const int mid = (area.left + area.right) / 2;
    CHECK(Count(image, PlotArea{area.left, area.top, mid, area.bottom}, border).inside > 40);
    CHECK(Count(image, PlotArea{mid, area.top, area.right, area.bottom}, border).inside == 0);
  }

  TEST_CASE("a chart at the minimum size with every element still renders inside its bounds") {
    Chart chart = SineChart();
    chart.vertical_markers = {50};
    chart.horizontal_markers = {1};
    PlotArea area;
    const Image image = RenderChart(chart, 64, 64, &area);
    CHECK(image.width == 64);
    CHECK(image.rgb.size() == 3u * 64 * 64);
    CHECK(area.left < area.right);
    CHECK(area.top < area.bottom);
  }

  TEST_CASE("panels are laid out in a grid, one chart per cell") {
    TempDir dir;
    const std::string path = dir.File("panels.png");
    std::vector<Chart> charts(3);
    const Color colors[3] = {{200, 0, 0}, {0, 150, 0}, {0, 0, 220}};
    for (int i = 0; i < 3; ++i) {
      charts[i].title = "panel " + std::to_string(i);
      charts[i].series = {Series{"s", {0, 1, 2}, {0, 1.0 * i, 2}, Style::kLine, colors[i]}};
    }
    WritePanelsPng(charts, 2, path, 320, 240);
    const Image image = ReadPng(path);
    REQUIRE(image.width == 640);
    REQUIRE(image.height == 480);
    for (int i = 0; i < 3; ++i) {
      CAPTURE(i);
      const int ox = (i % 2) * 320, oy = (i / 2) * 240;
      PlotArea cell{ox, oy, ox + 320, oy + 240};
      const ColorCount n = Count(image, cell, colors[i]);
      CHECK(n.inside > 50);
      CHECK(n.outside == 0);
    }
    // The fourth cell is empty background.
    CHECK(Count(image, PlotArea{320, 240, 640, 480}, kWhite).inside == 320 * 240);
    CHECK_THROWS_AS(WritePanelsPng({}, 2, dir.File("none.png")), std::runtime_error);
    CHECK_FALSE(fs::exists(dir.File("none.png")));
  }
}

TEST_SUITE("plot.histogram") {
  TEST_CASE("samples are binned into equal bins over their range") {
    const Histogram h = BinSamples({0, 1, 1, 2, 3, 3, 3, 4, std::nan("")}, 4);
    REQUIRE(h.bin_edges.size() == 5);
    CHECK(h.bin_edges.front() == 0);
    CHECK(h.bin_edges.back() == 4);
    REQUIRE(h.counts.size() == 4);
    CHECK(h.counts[0] == 1);  // 0
    CHECK(h.counts[1] == 2);  // 1 1
    CHECK(h.counts[2] == 1);  // 2
    CHECK(h.counts[3] == 4);  // 3 3 3 4 (the top edge belongs to the last bin)
    const Histogram clipped = BinSamples({-5, 0.5, 9}, 2, 0.0, 1.0);
    CHECK(clipped.counts[0] + clipped.counts[1] == 1);
    const Histogram same = BinSamples({2, 2, 2}, 3);
    CHECK(same.bin_edges.front() < 2);
    CHECK(same.bin_edges.back() > 2);
    CHECK_THROWS_AS(BinSamples({1, 2}, 0), std::runtime_error);
  }

  TEST_CASE("a histogram is written with its bars in the plot area, also on a log axis") {
    TempDir dir;
    std::vector<double> samples;
    for (int i = 0; i < 2000; ++i) samples.push_back(2.0 + std::pow((i * 7919 % 1000) / 1000.0, 3) * 10);
    Histogram h = BinSamples(samples, 40);
    h.title = "Frame latency";
    h.x_label = "ms";
    h.y_label = "frames";
    h.vertical_markers = {10.0};
    for (bool log_y : {false, true}) {
      CAPTURE(log_y);
      h.log_y = log_y;
      const std::string path = dir.File(log_y ? "log.png" : "lin.png");
      WriteHistogramPng(h, path, 800, 480);
      const Image image = ReadPng(path);
      REQUIRE(image.width == 800);
      REQUIRE(image.height == 480);
      PlotArea area;
      CHECK(RenderHistogram(h, 800, 480, &area).rgb == image.rgb);
      const ColorCount n = Count(image, area, PaletteColor(0));
      CHECK(n.inside > 1000);
      CHECK(n.outside == 0);
    }
  }

  TEST_CASE("a histogram with mismatched edges is rejected") {
    Histogram h;
    h.title = "broken";
    h.bin_edges = {0, 1};
    h.counts = {1, 2};
    CHECK_THROWS_WITH_AS(RenderHistogram(h, 640, 420), doctest::Contains("broken"), std::runtime_error);
    h.bin_edges = {0, 2, 1};
    CHECK_THROWS_AS(RenderHistogram(h, 640, 420), std::runtime_error);
  }
}

TEST_SUITE("plot.files") {
  TEST_CASE("an unwritable path gives an error naming it and leaves no file") {
    TempDir dir;
    const std::string blocker = dir.File("not_a_dir");
    std::ofstream(blocker) << "x";
    const Chart chart = SineChart();
    for (const std::string& path : {blocker + "/chart.png", dir.File("missing/dir/chart.png")}) {
      CAPTURE(path);
      CHECK_THROWS_WITH_AS(WriteChartPng(chart, path), doctest::Contains(path.c_str()), std::runtime_error);
      CHECK_FALSE(fs::exists(path));
    }
    CHECK(dir.Entries().size() == 1);  // only the blocker
  }

  TEST_CASE("a failed render names the path and leaves nothing behind") {
    TempDir dir;
    const std::string path = dir.File("bad.png");
    Chart chart;
    chart.series = {Series{"s", {0, 1}, {1}}};
    CHECK_THROWS_WITH_AS(WriteChartPng(chart, path), doctest::Contains(path.c_str()), std::runtime_error);
    CHECK(dir.Entries().empty());
  }

  TEST_CASE("atomic writes leave only the target, also when the rename fails") {
    TempDir dir;
    const std::string path = dir.File("chart.png");
    WriteChartPng(SineChart(), path, 320, 200);
    WriteChartPng(SineChart(), path, 400, 250);  // replaces the old file
    CHECK(ReadPng(path).width == 400);
    CHECK(dir.Entries() == std::vector<std::string>{"chart.png"});

    // A directory at the target makes the final rename fail: error, and the temporary is gone.
    const std::string blocked = dir.File("blocked.png");
    fs::create_directories(fs::path(blocked) / "inside");
    CHECK_THROWS_WITH_AS(WriteHistogramPng(BinSamples({1, 2, 3}, 3), blocked),
                         doctest::Contains(blocked.c_str()), std::runtime_error);
    std::vector<std::string> entries = dir.Entries();
    std::sort(entries.begin(), entries.end());
    CHECK(entries == std::vector<std::string>{"blocked.png", "chart.png"});
  }
}

}  // namespace
}  // namespace trajcast::plot
