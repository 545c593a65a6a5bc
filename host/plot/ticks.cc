// Axis ticks and their labels.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "host/plot/plot.h"
#include "host/plot/plot_internal.h"

namespace trajcast::plot {
namespace {

// The smallest 1/2/5 x 10^k that is >= raw (raw > 0).
double NiceStepAtLeast(double raw) {
  const double exponent = std::floor(std::log10(raw));
  const double base = std::pow(10.0, exponent);
  const double f = raw / base;
  const double mantissa = f <= 1.0 + 1e-12 ? 1.0 : f <= 2.0 + 1e-12 ? 2.0 : f <= 5.0 + 1e-12 ? 5.0 : 10.0;
  return mantissa * base;
}

double NextNiceStep(double step) {
  const double exponent = std::floor(std::log10(step) + 1e-9);
  const double base = std::pow(10.0, exponent);
  const double m = std::round(step / base);
  return m < 1.5 ? 2.0 * base : m < 3.5 ? 5.0 * base : 10.0 * base;
}

// Decimal places (possibly negative) at which step is an integer: 0.25 -> 2, 5000 -> -3.
int StepDecimals(double step) {
  int d = -static_cast<int>(std::floor(std::log10(step) + 1e-9));
  for (int extra = 0; extra < 4; ++extra, ++d) {
    const double scaled = step * std::pow(10.0, d);
    if (std::fabs(scaled - std::round(scaled)) <= 1e-6 * scaled) return d;
  }
  return d;
}

std::string Printf(const char* format, int precision, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, precision, value);
  return buffer;
}

std::string FixedLabel(double value, int decimals) { return Printf("%.*f", std::max(0, decimals), value); }

// Mantissa digits that show value at the step's precision.
int ScientificPrecision(double value, int decimals) {
  const int exponent = static_cast<int>(std::floor(std::log10(std::fabs(value)) + 1e-9));
  return std::clamp(exponent + decimals, 0, 15);
}

std::string ScientificLabel(double value, int precision) { return Printf("%.*e", precision, value); }

bool NearZero(double value, double step) { return std::fabs(value) <= std::fabs(step) * 1e-9; }

}  // namespace

Ticks NiceTicks(double lo, double hi, int max_ticks) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) throw std::runtime_error("NiceTicks: range is not finite");
  if (lo > hi) std::swap(lo, hi);
  max_ticks = std::max(1, max_ticks);
  if (hi - lo <= std::max(std::fabs(lo), std::fabs(hi)) * 1e-12) {  // a single value
    const double half = lo == 0.0 ? 1.0 : std::fabs(lo) * 0.1;
    lo -= half;
    hi += half;
  }
  const double raw = hi / max_ticks - lo / max_ticks;  // no overflow near DBL_MAX
  if (!std::isfinite(raw) || raw <= 0.0 || std::fabs(lo) > 1e306 || std::fabs(hi) > 1e306) {
    throw std::runtime_error("NiceTicks: range too large or too small to tick");
  }
  double step = NiceStepAtLeast(raw);
  double first = 0, last = 0;
  for (;;) {
    first = std::floor(lo / step + 1e-9);
    last = std::ceil(hi / step - 1e-9);
    if (last - first <= max_ticks) break;
    step = NextNiceStep(step);
  }
  Ticks ticks;
  ticks.step = step;
  for (double i = first; i <= last; i += 1.0) {
    const double v = i * step;
    ticks.values.push_back(NearZero(v, step) ? 0.0 : v);
  }
  return ticks;
}

std::vector<double> LogTicks(double lo, double hi) {
  if (!(lo > 0.0) || !std::isfinite(lo) || !std::isfinite(hi)) {
    throw std::runtime_error("LogTicks: range must be positive and finite");
  }
  if (lo > hi) std::swap(lo, hi);
  const double tolerance = 1e-9;
  const double l0 = std::log10(lo), l1 = std::log10(hi);  // l1 >= l0
  const int first = static_cast<int>(std::ceil(l0 - tolerance));
  const int last = static_cast<int>(std::floor(l1 + tolerance));
  std::vector<double> out;
  if (last - first + 1 < 4) {  // few powers of ten in range: add 2 and 5 x 10^k
    for (int k = first - 1; k <= last; ++k) {
      for (double m : {1.0, 2.0, 5.0}) {
        const double v = m * std::pow(10.0, k);
        if (v >= lo * (1 - tolerance) && v <= hi * (1 + tolerance)) out.push_back(v);
      }
    }
  } else {
    const int decades = last - first + 1;
    int every = 1;
    while (decades / every > 8) every = every == 1 ? 2 : every == 2 ? 5 : every * 2;
    for (int k = first; k <= last; ++k) {
      if (k % every == 0) out.push_back(std::pow(10.0, k));
    }
  }
  if (out.size() < 2) {  // under a factor of ~2.5: linear nice ticks read better
    out.clear();
    for (double v : NiceTicks(lo, hi, 5).values) {
      if (v >= lo * (1 - tolerance) && v <= hi * (1 + tolerance)) out.push_back(v);
    }
  }
  return out;
}

std::string FormatTick(double value, double step) {
  step = std::fabs(step);
  if (!(step > 0.0) || !std::isfinite(step)) step = std::fabs(value) > 0 ? std::fabs(value) : 1.0;
  if (NearZero(value, step) || value == 0.0) return "0";
  const int decimals = StepDecimals(step);
  std::string fixed = FixedLabel(value, decimals);
  std::string scientific = ScientificLabel(value, ScientificPrecision(value, decimals));
  return scientific.size() < fixed.size() ? scientific : fixed;
}

namespace internal {

std::vector<std::string> FormatAxisTicks(const std::vector<double>& values, double step, bool log_axis) {
  // One notation for the whole axis (the one with the narrower widest label), so the labels read
  // as a column; in scientific notation every mantissa gets the same digits. On a log axis each
  // value is formatted at its own precision.
  std::vector<std::string> fixed, scientific;
  size_t fixed_width = 0, scientific_width = 0;
  int precision = 0;
  for (double v : values) {
    const double s = log_axis ? v : step;
    if (!(NearZero(v, s) || v == 0.0))
      precision = std::max(precision, ScientificPrecision(v, StepDecimals(std::fabs(s))));
  }
  for (double v : values) {
    const double s = log_axis ? v : step;
    const int decimals = StepDecimals(std::fabs(s > 0 ? s : 1.0));
    if (NearZero(v, s) || v == 0.0) {  // "0.0" beside "0.5", but never "-0.0"
      fixed.push_back(FixedLabel(0.0, decimals));
      scientific.push_back("0");
      continue;
    }
    fixed.push_back(FixedLabel(v, decimals));
    scientific.push_back(ScientificLabel(v, log_axis ? ScientificPrecision(v, decimals) : precision));
    fixed_width = std::max(fixed_width, fixed.back().size());
    scientific_width = std::max(scientific_width, scientific.back().size());
  }
  return scientific_width < fixed_width ? scientific : fixed;
}

}  // namespace internal
}  // namespace trajcast::plot
