// Forecast error metrics, in pixels. pred and truth are [n][2*horizon] = (x,y) per future step.
//   mse: mean over windows, steps and both coordinates of (pred - truth)^2 (px^2; the paper's MSE)
//   per_step_rmse[s]: sqrt of that mean restricted to step s (both coordinates)
//   block_mse[b]: the mse restricted to steps [b*block, (b+1)*block) (the paper's Table 1)
//   displacement d = |pred - truth| (Euclidean, px) per window and step:
//   ade: mean d over windows and steps; fde: mean d at the last step;
//   median / p90 displacement: over all windows and steps (linear interpolation, as numpy).
#ifndef TRAJCAST_TOOLCHAIN_TRAIN_METRICS_H_
#define TRAJCAST_TOOLCHAIN_TRAIN_METRICS_H_

#include <cstdint>
#include <vector>

#include "toolchain/train/dataset.h"

namespace trajcast::train {

struct Metrics {
  size_t windows = 0;
  double mse = 0, ade = 0, fde = 0, median_displacement = 0, p90_displacement = 0;
  std::vector<double> per_step_rmse;  // [horizon]
  std::vector<double> block_mse;      // [ceil(horizon / block)]
};

// block >= 1; the last block may be shorter. Throws on mismatched shapes or an empty set.
Metrics ComputeMetrics(const Matrix& pred, const Matrix& truth, uint32_t block);

// p in [0, 1]; linear interpolation between order statistics (numpy's default). Empty -> NaN.
double Percentile(std::vector<double> values, double p);

}  // namespace trajcast::train

#endif  // TRAJCAST_TOOLCHAIN_TRAIN_METRICS_H_
