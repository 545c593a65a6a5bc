// PNG encoding (libpng's simplified API) and the atomic file writers.
#include <png.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "formats/atomic_file.h"
#include "host/plot/plot.h"

namespace trajcast::plot {
namespace {

// Render or encode failures get the path prefixed; atomic-write failures already name it.
template <typename Render>
std::vector<uint8_t> Encoded(const std::string& path, Render render) {
  try {
    return EncodePng(render());
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot write '" + path + "': " + e.what());
  }
}

}  // namespace

std::vector<uint8_t> EncodePng(const Image& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != 3 * static_cast<size_t>(image.width) * static_cast<size_t>(image.height)) {
    throw std::runtime_error("EncodePng: image of " + std::to_string(image.width) + "x" +
                             std::to_string(image.height) + " has " + std::to_string(image.rgb.size()) +
                             " bytes");
  }
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  png_alloc_size_t size = PNG_IMAGE_PNG_SIZE_MAX(png);
  std::vector<uint8_t> out(size);
  const int ok = png_image_write_to_memory(&png, out.data(), &size, 0, image.rgb.data(), 0, nullptr);
  const std::string message = png.message;
  png_image_free(&png);
  if (!ok) throw std::runtime_error("PNG encoding failed: " + message);
  out.resize(size);
  return out;
}

void WriteChartPng(const Chart& chart, const std::string& path, int width, int height) {
  formats::WriteFileAtomically(path, Encoded(path, [&] { return RenderChart(chart, width, height); }));
}

void WriteHistogramPng(const Histogram& h, const std::string& path, int width, int height) {
  formats::WriteFileAtomically(path, Encoded(path, [&] { return RenderHistogram(h, width, height); }));
}

void WritePanelsPng(const std::vector<Chart>& charts, int columns, const std::string& path, int panel_width,
                    int panel_height) {
  const auto render = [&] {
    if (charts.empty()) throw std::runtime_error("no charts to lay out");
    if (columns < 1) throw std::runtime_error("columns must be >= 1, got " + std::to_string(columns));
    const int cols = std::min(columns, static_cast<int>(charts.size()));
    const int rows = (static_cast<int>(charts.size()) + cols - 1) / cols;
    if (static_cast<long long>(cols) * panel_width > 16384 ||
        static_cast<long long>(rows) * panel_height > 16384) {
      throw std::runtime_error("panel grid is larger than 16384 px");
    }
    Image out;
    out.width = cols * panel_width;
    out.height = rows * panel_height;
    out.rgb.assign(3 * static_cast<size_t>(out.width) * static_cast<size_t>(out.height), 255);
    const size_t row_bytes = 3 * static_cast<size_t>(panel_width);
    for (size_t i = 0; i < charts.size(); ++i) {
      const Image panel = RenderChart(charts[i], panel_width, panel_height);
      const size_t ox = (i % static_cast<size_t>(cols)) * static_cast<size_t>(panel_width);
      const size_t oy = (i / static_cast<size_t>(cols)) * static_cast<size_t>(panel_height);
      for (int y = 0; y < panel_height; ++y) {
        std::memcpy(&out.rgb[3 * ((oy + static_cast<size_t>(y)) * static_cast<size_t>(out.width) + ox)],
                    &panel.rgb[static_cast<size_t>(y) * row_bytes], row_bytes);
      }
    }
    return out;
  };
  formats::WriteFileAtomically(path, Encoded(path, render));
}

}  // namespace trajcast::plot
