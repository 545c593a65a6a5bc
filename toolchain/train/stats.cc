#include "toolchain/train/stats.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "toolchain/train/metrics.h"
#include "toolchain/train/windows.h"

namespace trajcast::train {

WindowErrors PerWindowErrors(const Matrix& pred, const Matrix& truth) {
  if (pred.rows() != truth.rows() || pred.cols() != truth.cols() || pred.cols() % 2 != 0 || pred.cols() == 0) {
    throw std::runtime_error("per-window errors: shapes differ");
  }
  const Eigen::Index steps = pred.cols() / 2;
  WindowErrors e;
  for (Eigen::Index r = 0; r < pred.rows(); ++r) {
    double se = 0, disp = 0, last = 0;
    for (Eigen::Index s = 0; s < steps; ++s) {
      const double dx = static_cast<double>(pred(r, 2 * s)) - truth(r, 2 * s);
      const double dy = static_cast<double>(pred(r, 2 * s + 1)) - truth(r, 2 * s + 1);
      se += dx * dx + dy * dy;
      last = std::sqrt(dx * dx + dy * dy);
      disp += last;
    }
    e.mse.push_back(se / static_cast<double>(2 * steps));
    e.ade.push_back(disp / static_cast<double>(steps));
    e.fde.push_back(last);
  }
  return e;
}

ClusterBootstrap::ClusterBootstrap(const std::vector<std::string>& cluster, uint32_t resamples, uint64_t seed) {
  if (cluster.empty()) throw std::runtime_error("bootstrap: no windows");
  std::map<std::string, size_t> id;
  for (const auto& c : cluster) {
    auto it = id.find(c);
    if (it == id.end()) {
      it = id.emplace(c, members_.size()).first;
      members_.emplace_back();
    }
    members_[it->second].push_back(cluster_of_.size());
    cluster_of_.push_back(it->second);
  }
  uint64_t state = seed ^ 0xB0075712A9ull;
  const size_t k = members_.size();
  weights_.assign(resamples, std::vector<uint32_t>(k, 0));
  for (auto& w : weights_) {
    for (size_t i = 0; i < k; ++i) ++w[static_cast<size_t>(SplitMix64(&state) % k)];
  }
}

namespace {

Interval Percentiles(double stat, std::vector<double> samples) {
  Interval r;
  r.mean = stat;
  r.lo = Percentile(samples, 0.025);
  r.hi = Percentile(std::move(samples), 0.975);
  return r;
}

// Sum of v per cluster.
std::vector<double> ClusterSums(const std::vector<std::vector<size_t>>& members, const std::vector<double>& v) {
  std::vector<double> s(members.size(), 0.0);
  for (size_t c = 0; c < members.size(); ++c) {
    for (size_t i : members[c]) s[c] += v[i];
  }
  return s;
}

}  // namespace

Interval ClusterBootstrap::Mean(const std::vector<double>& v) const {
  return Difference(v, std::vector<double>(v.size(), 0.0));
}

Interval ClusterBootstrap::Difference(const std::vector<double>& a, const std::vector<double>& b) const {
  if (a.size() != windows() || b.size() != windows()) throw std::runtime_error("bootstrap: wrong number of values");
  std::vector<double> d(a.size());
  for (size_t i = 0; i < a.size(); ++i) d[i] = a[i] - b[i];
  const std::vector<double> sums = ClusterSums(members_, d);
  double total = 0;
  for (double x : d) total += x;
  std::vector<double> samples;
  samples.reserve(weights_.size());
  for (const auto& w : weights_) {
    double s = 0, n = 0;
    for (size_t c = 0; c < w.size(); ++c) {
      s += w[c] * sums[c];
      n += static_cast<double>(w[c]) * static_cast<double>(members_[c].size());
    }
    samples.push_back(s / n);
  }
  return Percentiles(total / static_cast<double>(d.size()), std::move(samples));
}

Interval ClusterBootstrap::Ratio(const std::vector<double>& a, const std::vector<double>& b) const {
  if (a.size() != windows() || b.size() != windows()) throw std::runtime_error("bootstrap: wrong number of values");
  const std::vector<double> sa = ClusterSums(members_, a), sb = ClusterSums(members_, b);
  double ta = 0, tb = 0;
  for (size_t c = 0; c < sa.size(); ++c) ta += sa[c], tb += sb[c];
  std::vector<double> samples;
  samples.reserve(weights_.size());
  for (const auto& w : weights_) {
    double na = 0, nb = 0;
    for (size_t c = 0; c < w.size(); ++c) {
      na += w[c] * sa[c];
      nb += w[c] * sb[c];
    }
    samples.push_back(nb > 0 ? na / nb : NAN);
  }
  return Percentiles(tb > 0 ? ta / tb : NAN, std::move(samples));
}

}  // namespace trajcast::train
