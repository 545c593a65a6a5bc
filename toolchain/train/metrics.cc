#include "toolchain/train/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace trajcast::train {

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double pos = p * static_cast<double>(values.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(values.size() - 1, lo + 1);
  const double frac = pos - static_cast<double>(lo);
  return values[lo] + (values[hi] - values[lo]) * frac;
}

Metrics ComputeMetrics(const Matrix& pred, const Matrix& truth, uint32_t block) {
  if (pred.rows() != truth.rows() || pred.cols() != truth.cols() || pred.cols() % 2 != 0) {
    throw std::runtime_error("metrics: prediction and truth shapes differ");
  }
  if (pred.rows() == 0 || pred.cols() == 0) throw std::runtime_error("metrics: empty evaluation set");
  if (block == 0) throw std::runtime_error("metrics: block must be >= 1");
  const size_t n = static_cast<size_t>(pred.rows());
  const size_t horizon = static_cast<size_t>(pred.cols() / 2);
  const size_t blocks = (horizon + block - 1) / block;
  Metrics m;
  m.windows = n;
  std::vector<double> step_se(horizon, 0.0);
  std::vector<double> disp;
  disp.reserve(n * horizon);
  double sum_d = 0, sum_fde = 0;
  for (size_t r = 0; r < n; ++r) {
    for (size_t s = 0; s < horizon; ++s) {
      const double dx = static_cast<double>(pred(r, 2 * s)) - truth(r, 2 * s);
      const double dy = static_cast<double>(pred(r, 2 * s + 1)) - truth(r, 2 * s + 1);
      step_se[s] += dx * dx + dy * dy;
      const double d = std::sqrt(dx * dx + dy * dy);
      disp.push_back(d);
      sum_d += d;
      if (s + 1 == horizon) sum_fde += d;
    }
  }
  double total = 0;
  m.per_step_rmse.resize(horizon);
  m.block_mse.assign(blocks, 0.0);
  std::vector<size_t> block_steps(blocks, 0);
  for (size_t s = 0; s < horizon; ++s) {
    total += step_se[s];
    m.per_step_rmse[s] = std::sqrt(step_se[s] / (2.0 * static_cast<double>(n)));
    m.block_mse[s / block] += step_se[s];
    ++block_steps[s / block];
  }
  for (size_t b = 0; b < blocks; ++b) {
    m.block_mse[b] /= 2.0 * static_cast<double>(n * block_steps[b]);
  }
  m.mse = total / (2.0 * static_cast<double>(n * horizon));
  m.ade = sum_d / static_cast<double>(n * horizon);
  m.fde = sum_fde / static_cast<double>(n);
  m.median_displacement = Percentile(disp, 0.5);
  m.p90_displacement = Percentile(disp, 0.9);
  return m;
}

}  // namespace trajcast::train
