// Per-window errors and cluster-bootstrap intervals for comparing forecasters on the same windows.
//
// Windows of one sequence are correlated (same drive, same camera, often the same vehicle), so
// intervals resample whole sequences with replacement (a cluster bootstrap), not windows. A
// metric on a resample is the mean of the per-window values of the windows it holds, counted as
// often as their sequence was drawn. Paired differences use the same resamples for both methods.
// The interval is the percentile interval (2.5 %, 97.5 %) of the resampled statistic.
#ifndef TRAJCAST_TOOLCHAIN_TRAIN_STATS_H_
#define TRAJCAST_TOOLCHAIN_TRAIN_STATS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "toolchain/train/dataset.h"

namespace trajcast::train {

// One value per window: mse (mean over steps and x, y of the squared error, px^2), ade (mean
// Euclidean displacement over steps, px), fde (displacement at the last step, px). Their means
// over windows are the metrics of metrics.h.
struct WindowErrors {
  std::vector<double> mse, ade, fde;
};
// pred and truth [n][2*horizon] pixels. Throws on mismatched shapes.
WindowErrors PerWindowErrors(const Matrix& pred, const Matrix& truth);

struct Interval {
  double mean = 0, lo = 0, hi = 0;  // statistic on the data, 2.5 % and 97.5 % of the resamples
};

// Cluster bootstrap: `cluster[i]` names window i's group (its sequence). `resamples` draws with a
// splitmix64 stream from `seed`, so intervals are reproducible across platforms.
class ClusterBootstrap {
 public:
  ClusterBootstrap(const std::vector<std::string>& cluster, uint32_t resamples, uint64_t seed);
  size_t windows() const { return cluster_of_.size(); }
  size_t clusters() const { return members_.size(); }
  uint32_t resamples() const { return static_cast<uint32_t>(weights_.size()); }
  // The mean of v and its interval. v has one value per window.
  Interval Mean(const std::vector<double>& v) const;
  // mean(a) - mean(b), paired (same windows, same resamples).
  Interval Difference(const std::vector<double>& a, const std::vector<double>& b) const;
  // mean(a) / mean(b), paired.
  Interval Ratio(const std::vector<double>& a, const std::vector<double>& b) const;

 private:
  std::vector<size_t> cluster_of_;
  std::vector<std::vector<size_t>> members_;
  std::vector<std::vector<uint32_t>> weights_;  // [resample][cluster]: times drawn
};

}  // namespace trajcast::train

#endif  // TRAJCAST_TOOLCHAIN_TRAIN_STATS_H_
