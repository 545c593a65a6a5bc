// The learned regressors of the baselines (declared in baselines.h): least squares, ridge and the
// CART regression tree.
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "toolchain/train/baselines.h"

namespace trajcast::train {

using Index = Eigen::Index;

namespace {

// x W + b, row by row; `who` names the regressor when x has the wrong width.
MatrixD Affine(const MatrixD& x, const MatrixD& weights, const std::vector<double>& bias, const char* who) {
  if (x.cols() != weights.rows()) throw std::runtime_error(std::string(who) + ": input width differs");
  MatrixD out = x * weights;
  for (Index r = 0; r < out.rows(); ++r) {
    for (Index k = 0; k < out.cols(); ++k) out(r, k) += bias[static_cast<size_t>(k)];
  }
  return out;
}

}  // namespace

// ---------------------------------------------------------------- linear regression

void LinearRegression::Fit(const MatrixD& x, const MatrixD& y) {
  if (x.rows() != y.rows() || x.rows() == 0) throw std::runtime_error("linear regression: bad shapes");
  const Eigen::RowVectorXd xm = x.colwise().mean();
  const Eigen::RowVectorXd ym = y.colwise().mean();
  const Eigen::MatrixXd xc = x.rowwise() - xm;
  const Eigen::MatrixXd yc = y.rowwise() - ym;
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(xc);
  weights = cod.solve(yc);
  const Eigen::RowVectorXd b = ym - xm * Eigen::MatrixXd(weights);
  bias.assign(b.data(), b.data() + b.size());
}

MatrixD LinearRegression::Predict(const MatrixD& x) const { return Affine(x, weights, bias, "linear regression"); }

// ---------------------------------------------------------------- ridge

void RidgeRegression::Fit(const MatrixD& x, const MatrixD& y, double penalty) {
  if (x.rows() != y.rows() || x.rows() == 0) throw std::runtime_error("ridge: bad shapes");
  lambda = penalty;
  const Eigen::RowVectorXd xm = x.colwise().mean(), ym = y.colwise().mean();
  const Eigen::MatrixXd xc = x.rowwise() - xm, yc = y.rowwise() - ym;
  Eigen::MatrixXd g = xc.transpose() * xc;
  g.diagonal().array() += penalty;
  weights = g.ldlt().solve(xc.transpose() * yc);
  const Eigen::RowVectorXd b = ym - xm * Eigen::MatrixXd(weights);
  bias.assign(b.data(), b.data() + b.size());
}

MatrixD RidgeRegression::Predict(const MatrixD& x) const { return Affine(x, weights, bias, "ridge"); }

// ---------------------------------------------------------------- ridge penalty, grouped CV

std::vector<uint32_t> GroupKFoldAssign(const std::vector<std::string>& groups, uint32_t k) {
  std::map<std::string, size_t> size;
  for (const auto& g : groups) ++size[g];
  if (k < 2 || k > size.size()) throw std::runtime_error("grouped folds: need 2 <= folds <= groups");
  std::vector<std::pair<std::string, size_t>> order(size.begin(), size.end());  // name order
  std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  std::vector<size_t> held(k, 0);
  std::map<std::string, uint32_t> fold_of;
  for (const auto& [name, n] : order) {
    const uint32_t f = static_cast<uint32_t>(std::min_element(held.begin(), held.end()) - held.begin());
    fold_of[name] = f;
    held[f] += n;
  }
  std::vector<uint32_t> out;
  out.reserve(groups.size());
  for (const auto& g : groups) out.push_back(fold_of.at(g));
  return out;
}

namespace {

// One inner fold: the training rows' ridge path, evaluated on the held-out rows for any lambda
// through the eigendecomposition of the centred Gram matrix (W = V (D + lambda)^-1 V' Xc' Yc).
class RidgePath {
 public:
  RidgePath(const MatrixD& x, const MatrixD& y, const std::vector<uint32_t>& fold, uint32_t k) {
    std::vector<Index> tr, te;
    for (size_t i = 0; i < fold.size(); ++i) (fold[i] == k ? te : tr).push_back(static_cast<Index>(i));
    const MatrixD xt = x(tr, Eigen::all), yt = y(tr, Eigen::all);
    xm_ = xt.colwise().mean();
    ym_ = yt.colwise().mean();
    const MatrixD xc = xt.rowwise() - xm_, yc = yt.rowwise() - ym_;
    Eigen::SelfAdjointEigenSolver<MatrixD> eig(xc.transpose() * xc);
    d_ = eig.eigenvalues();
    v_ = eig.eigenvectors();
    b_ = v_.transpose() * (xc.transpose() * yc);
    xh_ = (x(te, Eigen::all).rowwise() - xm_) * v_;  // held-out inputs, centred, in the eigenbasis
    yh_ = y(te, Eigen::all).rowwise() - ym_;
  }
  // Held-out MSE (mean over rows and outputs) at `lambda`.
  double Mse(double lambda) const {
    const Eigen::VectorXd inv = (d_.array() + lambda).inverse();
    const MatrixD pred = xh_ * (inv.asDiagonal() * b_);
    return (pred - yh_).squaredNorm() / static_cast<double>(yh_.size());
  }

 private:
  Eigen::RowVectorXd xm_, ym_;
  Eigen::VectorXd d_;
  MatrixD v_, b_, xh_, yh_;
};

}  // namespace

RidgeSelection ChooseRidgeByGroupedCv(const MatrixD& x, const MatrixD& y, const std::vector<std::string>& groups,
                                      uint32_t max_folds) {
  if (groups.size() != static_cast<size_t>(x.rows()) || x.rows() != y.rows()) {
    throw std::runtime_error("ridge grouped CV: one group per row expected");
  }
  RidgeSelection sel;
  sel.method = "grouped_cv";
  sel.groups = static_cast<uint32_t>(std::set<std::string>(groups.begin(), groups.end()).size());
  sel.inner_folds = std::min(max_folds, sel.groups);
  const std::vector<uint32_t> fold = GroupKFoldAssign(groups, sel.inner_folds);
  std::vector<RidgePath> paths;
  for (uint32_t k = 0; k < sel.inner_folds; ++k) paths.emplace_back(x, y, fold, k);
  auto score = [&](int e) {
    double s = 0;
    for (const auto& p : paths) s += p.Mse(std::pow(10.0, e / 4.0));
    return s / static_cast<double>(paths.size());
  };
  // Quarter-decade exponents: 1e-2..1e7, extended two decades at a time up to 1e12 / down to 1e-6.
  constexpr int kLo = -8, kHi = 28, kLoMax = -24, kHiMax = 48, kStep = 8;
  std::map<int, double> scores;
  for (int e = kLo; e <= kHi; ++e) scores[e] = score(e);
  for (;;) {
    const auto best = std::min_element(scores.begin(), scores.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
    const int lo = scores.begin()->first, hi = scores.rbegin()->first;
    if (best->first == hi && hi < kHiMax) {
      for (int e = hi + 1; e <= std::min(hi + kStep, kHiMax); ++e) scores[e] = score(e);
    } else if (best->first == lo && lo > kLoMax) {
      for (int e = std::max(lo - kStep, kLoMax); e < lo; ++e) scores[e] = score(e);
    } else {
      sel.lambda = std::pow(10.0, best->first / 4.0);
      sel.at_edge = best->first == lo || best->first == hi;
      break;
    }
    sel.extended = true;
  }
  for (const auto& [e, v] : scores) sel.grid.push_back(std::pow(10.0, e / 4.0)), sel.score.push_back(v);
  return sel;
}

nlohmann::json RidgeSelection::ToJson() const {
  nlohmann::json j = {{"lambda", lambda}, {"method", method}, {"inner_folds", inner_folds}, {"groups", groups},
                      {"grid_lo", grid.empty() ? 0.0 : grid.front()}, {"grid_hi", grid.empty() ? 0.0 : grid.back()},
                      {"grid_extended", extended}, {"at_grid_edge", at_edge}};
  if (!why.empty()) j["why"] = why;
  return j;
}

// ---------------------------------------------------------------- decision tree

namespace {

constexpr double kFeatureThreshold = 1e-7;  // features differing by at most this are not split
constexpr double kEpsilon = 2.220446049250313e-16;

// The samples [start, end) of one node: per-output sums of y into *total, and the impurity
// (squared error averaged over outputs).
double NodeImpurity(const MatrixD& y, const std::vector<Index>& samples, size_t start, size_t end,
                    std::vector<double>* total) {
  const size_t count = end - start;
  std::fill(total->begin(), total->end(), 0.0);
  double sq = 0;
  for (size_t i = start; i < end; ++i) {
    for (Index k = 0; k < y.cols(); ++k) {
      const double v = y(samples[i], k);
      (*total)[static_cast<size_t>(k)] += v;
      sq += v * v;
    }
  }
  double impurity = sq / static_cast<double>(count);
  for (const double t : *total) {
    const double mu = t / static_cast<double>(count);
    impurity -= mu * mu;
  }
  return impurity / static_cast<double>(y.cols());
}

struct SplitChoice {
  int32_t feature = -1;  // -1: no split
  double threshold = 0;
};

// The split of the samples [start, end) that maximises the impurity decrease (its proxy: the sum
// over both sides of squared sums over counts), scanning every feature in index order.
class SplitSearch {
 public:
  SplitSearch(const Matrix& x, const MatrixD& y) : x_(x), y_(y), left_(static_cast<size_t>(y.cols())) {}

  SplitChoice Best(const std::vector<Index>& samples, size_t start, size_t end, const std::vector<double>& total) {
    SplitChoice best;
    double best_proxy = -std::numeric_limits<double>::infinity();
    for (Index f = 0; f < x_.cols(); ++f) {
      sorted_.clear();
      for (size_t i = start; i < end; ++i) sorted_.emplace_back(x_(samples[i], f), samples[i]);
      std::stable_sort(sorted_.begin(), sorted_.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
      if (static_cast<double>(sorted_.back().first) <= static_cast<double>(sorted_.front().first) + kFeatureThreshold) {
        continue;
      }
      ScanFeature(static_cast<int32_t>(f), total, &best, &best_proxy);
    }
    return best;
  }

 private:
  void ScanFeature(int32_t f, const std::vector<double>& total, SplitChoice* best, double* best_proxy) {
    std::fill(left_.begin(), left_.end(), 0.0);
    const size_t count = sorted_.size();
    for (size_t pos = 1; pos < count; ++pos) {
      for (Index k = 0; k < y_.cols(); ++k) left_[static_cast<size_t>(k)] += y_(sorted_[pos - 1].second, k);
      const double a = sorted_[pos - 1].first, b = sorted_[pos].first;
      if (b <= a + kFeatureThreshold) continue;
      const double nl = static_cast<double>(pos), nr = static_cast<double>(count - pos);
      double proxy = 0;
      for (size_t k = 0; k < left_.size(); ++k) {
        const double r = total[k] - left_[k];
        proxy += left_[k] * left_[k] / nl + r * r / nr;
      }
      if (proxy > *best_proxy) {
        *best_proxy = proxy;
        best->feature = f;
        double t = a / 2.0 + b / 2.0;
        if (t == b || !std::isfinite(t)) t = a;
        best->threshold = t;
      }
    }
  }

  const Matrix& x_;
  const MatrixD& y_;
  std::vector<double> left_;
  std::vector<std::pair<float, Index>> sorted_;
};

}  // namespace

void DecisionTree::Fit(const Matrix& x, const MatrixD& y) {
  if (x.rows() != y.rows() || x.rows() == 0) throw std::runtime_error("decision tree: bad shapes");
  const Index n = x.rows(), m = y.cols();
  nodes.clear();
  std::vector<std::vector<double>> leaf_values;
  std::vector<Index> samples(static_cast<size_t>(n));
  std::iota(samples.begin(), samples.end(), 0);
  struct Pending {
    size_t start, end;
    int32_t node;
  };
  nodes.emplace_back();
  std::vector<Pending> stack{{0, samples.size(), 0}};
  std::vector<double> total(static_cast<size_t>(m));
  SplitSearch search(x, y);
  while (!stack.empty()) {
    const Pending p = stack.back();
    stack.pop_back();
    const size_t count = p.end - p.start;
    const double impurity = NodeImpurity(y, samples, p.start, p.end, &total);
    const SplitChoice best = count >= 2 && impurity > kEpsilon ? search.Best(samples, p.start, p.end, total) : SplitChoice{};
    if (best.feature < 0) {
      std::vector<double> v(static_cast<size_t>(m));
      for (size_t k = 0; k < v.size(); ++k) v[k] = total[k] / static_cast<double>(count);
      nodes[static_cast<size_t>(p.node)].value = static_cast<int32_t>(leaf_values.size());
      leaf_values.push_back(std::move(v));
      continue;
    }
    const auto mid = std::stable_partition(
        samples.begin() + static_cast<std::ptrdiff_t>(p.start), samples.begin() + static_cast<std::ptrdiff_t>(p.end),
        [&](Index s) { return static_cast<double>(x(s, best.feature)) <= best.threshold; });
    const size_t split = static_cast<size_t>(mid - samples.begin());
    const int32_t l = static_cast<int32_t>(nodes.size());
    nodes.emplace_back();
    nodes.emplace_back();
    Node& node = nodes[static_cast<size_t>(p.node)];
    node.feature = best.feature;
    node.threshold = best.threshold;
    node.left = l;
    node.right = l + 1;
    stack.push_back({split, p.end, l + 1});
    stack.push_back({p.start, split, l});
  }
  values.resize(static_cast<Index>(leaf_values.size()), m);
  for (size_t i = 0; i < leaf_values.size(); ++i) {
    for (Index k = 0; k < m; ++k) values(static_cast<Index>(i), k) = leaf_values[i][static_cast<size_t>(k)];
  }
}

MatrixD DecisionTree::Predict(const Matrix& x) const {
  if (nodes.empty()) throw std::runtime_error("decision tree: not fitted");
  MatrixD out(x.rows(), values.cols());
  for (Index r = 0; r < x.rows(); ++r) {
    size_t i = 0;
    while (nodes[i].feature >= 0) {
      if (nodes[i].feature >= x.cols()) throw std::runtime_error("decision tree: input width differs");
      i = static_cast<size_t>(static_cast<double>(x(r, nodes[i].feature)) <= nodes[i].threshold ? nodes[i].left
                                                                                              : nodes[i].right);
    }
    out.row(r) = values.row(nodes[i].value);
  }
  return out;
}

size_t DecisionTree::depth() const {
  if (nodes.empty()) return 0;
  size_t best = 0;
  std::vector<std::pair<size_t, size_t>> stack{{0, 0}};
  while (!stack.empty()) {
    const auto [i, dep] = stack.back();
    stack.pop_back();
    best = std::max(best, dep);
    if (nodes[i].feature >= 0) {
      stack.push_back({static_cast<size_t>(nodes[i].left), dep + 1});
      stack.push_back({static_cast<size_t>(nodes[i].right), dep + 1});
    }
  }
  return best;
}

}  // namespace trajcast::train
