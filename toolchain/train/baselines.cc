#include "toolchain/train/baselines.h"

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <vector>

#include "toolchain/train/methods.h"
#include "trajcast/extrapolate.h"

namespace trajcast::train {
namespace {

using Index = Eigen::Index;

void CheckPast(const Matrix& past, int min_steps, const char* who) {
  if (past.cols() < 2 * min_steps || past.cols() % 2 != 0) {
    throw std::runtime_error(std::string(who) + ": needs at least " + std::to_string(min_steps) +
                             " past steps");
  }
}

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

// ---------------------------------------------------------------- parameter-free

Matrix PredictMean(const Matrix& past, uint32_t horizon) {
  CheckPast(past, 1, "mean");
  const Index steps = past.cols() / 2;
  Matrix out(past.rows(), 2 * static_cast<Index>(horizon));
  for (Index r = 0; r < past.rows(); ++r) {
    double sx = 0, sy = 0;
    for (Index t = 0; t < steps; ++t) {
      sx += past(r, 2 * t);
      sy += past(r, 2 * t + 1);
    }
    for (uint32_t k = 0; k < horizon; ++k) {
      out(r, 2 * k) = static_cast<float>(sx / static_cast<double>(steps));
      out(r, 2 * k + 1) = static_cast<float>(sy / static_cast<double>(steps));
    }
  }
  return out;
}

Matrix PredictLastValue(const Matrix& past, uint32_t horizon) {
  CheckPast(past, 1, "last_value");
  Matrix out(past.rows(), 2 * static_cast<Index>(horizon));
  for (Index r = 0; r < past.rows(); ++r) {
    for (uint32_t k = 0; k < horizon; ++k) {
      out(r, 2 * k) = past(r, past.cols() - 2);
      out(r, 2 * k + 1) = past(r, past.cols() - 1);
    }
  }
  return out;
}

Matrix PredictConstantVelocity(const Matrix& past, uint32_t horizon) {
  CheckPast(past, 2, "constant_velocity");
  const Index c = past.cols();
  Matrix out(past.rows(), 2 * static_cast<Index>(horizon));
  std::vector<double> row(2 * static_cast<size_t>(horizon));
  for (Index r = 0; r < past.rows(); ++r) {
    ExtrapolateConstantVelocity<double>(past(r, c - 2), past(r, c - 1), past(r, c - 4), past(r, c - 3), 1, horizon,
                                        row.data());
    for (size_t j = 0; j < row.size(); ++j) out(r, static_cast<Index>(j)) = static_cast<float>(row[j]);
  }
  return out;
}

Matrix PredictConstantAcceleration(const Matrix& past, uint32_t horizon) {
  if (past.cols() < 6) return PredictConstantVelocity(past, horizon);
  const Index c = past.cols();
  Matrix out(past.rows(), 2 * static_cast<Index>(horizon));
  for (Index r = 0; r < past.rows(); ++r) {
    for (int a = 0; a < 2; ++a) {
      const double p1 = past(r, c - 2 + a), p2 = past(r, c - 4 + a), p3 = past(r, c - 6 + a);
      const double v = p1 - p2, acc = p1 - 2 * p2 + p3;
      for (uint32_t k = 0; k < horizon; ++k) {
        const double kk = k + 1.0;
        out(r, 2 * k + a) = static_cast<float>(p1 + kk * v + kk * (kk + 1) / 2 * acc);
      }
    }
  }
  return out;
}

Matrix PredictPolynomial(const Matrix& past, uint32_t horizon, uint32_t degree, uint32_t span) {
  const Index steps = past.cols() / 2;
  if (degree < 1 || degree > 2 || span <= degree || span > steps) {
    throw std::runtime_error("smoothed extrapolation: need degree 1 or 2 and degree < span <= alpha");
  }
  // Times t = -(span-1)..0 relative to the last step; the fit's value at t = k is a fixed linear
  // combination of the last `span` positions, computed once: c_k = [1 k k^2] (A'A)^-1 A'.
  Eigen::MatrixXd a(span, degree + 1);
  for (uint32_t i = 0; i < span; ++i) {
    const double t = static_cast<double>(i) - static_cast<double>(span - 1);
    for (uint32_t d = 0; d <= degree; ++d) a(i, d) = std::pow(t, d);
  }
  const Eigen::MatrixXd pinv = (a.transpose() * a).ldlt().solve(a.transpose());  // [degree+1][span]
  Eigen::MatrixXd coef(horizon, span);
  for (uint32_t k = 0; k < horizon; ++k) {
    Eigen::RowVectorXd basis(degree + 1);
    for (uint32_t d = 0; d <= degree; ++d) basis(d) = std::pow(static_cast<double>(k + 1), d);
    coef.row(k) = basis * pinv;
  }
  Matrix out(past.rows(), 2 * static_cast<Index>(horizon));
  for (Index r = 0; r < past.rows(); ++r) {
    for (int c = 0; c < 2; ++c) {
      for (uint32_t k = 0; k < horizon; ++k) {
        double v = 0;
        for (uint32_t i = 0; i < span; ++i) v += coef(k, i) * past(r, 2 * (steps - span + i) + c);
        out(r, 2 * k + c) = static_cast<float>(v);
      }
    }
  }
  return out;
}

// ---------------------------------------------------------------- Kalman filter

namespace {

struct Kf {
  double x = 0, v = 0, p00 = 0, p01 = 0, p11 = 0;
  void Start(double z0, double z1, double r) {
    x = z1;
    v = z1 - z0;
    p00 = r;
    p01 = r;
    p11 = 2 * r;
  }
  void Predict(double q) {
    x += v;
    const double n00 = p00 + 2 * p01 + p11 + q / 3, n01 = p01 + p11 + q / 2, n11 = p11 + q;
    p00 = n00;
    p01 = n01;
    p11 = n11;
  }
  // Returns the innovation log-likelihood term.
  double Update(double z, double r) {
    const double s = p00 + r, e = z - x;
    const double k0 = p00 / s, k1 = p01 / s;
    x += k0 * e;
    v += k1 * e;
    const double n00 = p00 - k0 * p00, n01 = p01 - k0 * p01, n11 = p11 - k1 * p01;
    p00 = n00;
    p01 = n01;
    p11 = n11;
    return -0.5 * (std::log(2 * M_PI * s) + e * e / s);
  }
};

}  // namespace

double KalmanLogLikelihood(const Matrix& series, int axis, double q, double r) {
  const Index steps = series.cols() / 2;
  double ll = 0;
  for (Index row = 0; row < series.rows(); ++row) {
    Kf kf;
    kf.Start(series(row, axis), series(row, 2 + axis), r);
    for (Index t = 2; t < steps; ++t) {
      kf.Predict(q);
      ll += kf.Update(series(row, 2 * t + axis), r);
    }
  }
  return ll;
}

KalmanParams FitKalman(const Matrix& series) {
  if (series.cols() < 6 || series.rows() == 0) throw std::runtime_error("kalman: need series of >= 3 steps");
  KalmanParams out;
  for (int axis = 0; axis < 2; ++axis) {
    double best = -std::numeric_limits<double>::infinity(), bq = 0, br = 0;
    auto search = [&](double q_lo, double r_lo, double step, int count) {
      const double q0 = bq, r0 = br;
      (void)q0;
      (void)r0;
      for (int i = 0; i < count; ++i) {
        for (int j = 0; j < count; ++j) {
          const double lq = q_lo + step * i, lr = r_lo + step * j;
          const double ll = KalmanLogLikelihood(series, axis, std::pow(10.0, lq), std::pow(10.0, lr));
          if (ll > best) {
            best = ll;
            bq = lq;
            br = lr;
          }
        }
      }
    };
    search(-4.0, -4.0, 0.25, 33);
    search(bq - 0.25, br - 0.25, 0.025, 21);
    out.q[static_cast<size_t>(axis)] = std::pow(10.0, bq);
    out.r[static_cast<size_t>(axis)] = std::pow(10.0, br);
    out.log_likelihood[static_cast<size_t>(axis)] = best;
  }
  return out;
}

Matrix PredictKalman(const KalmanParams& p, const Matrix& past, uint32_t horizon) {
  CheckPast(past, 2, "kalman");
  const Index steps = past.cols() / 2;
  Matrix out(past.rows(), 2 * static_cast<Index>(horizon));
  for (Index row = 0; row < past.rows(); ++row) {
    for (int a = 0; a < 2; ++a) {
      const double q = p.q[static_cast<size_t>(a)], r = p.r[static_cast<size_t>(a)];
      Kf kf;
      kf.Start(past(row, a), past(row, 2 + a), r);
      for (Index t = 2; t < steps; ++t) {
        kf.Predict(q);
        kf.Update(past(row, 2 * t + a), r);
      }
      for (uint32_t k = 0; k < horizon; ++k) out(row, 2 * k + a) = static_cast<float>(kf.x + (k + 1.0) * kf.v);
    }
  }
  return out;
}

// ---------------------------------------------------------------- the set

namespace {

// Inputs / targets of the learned regressors: pixels, or relative to the last past position.
Matrix RegressorInputs(const Matrix& past, bool relative) {
  Matrix x = past;
  if (relative) {
    for (Index r = 0; r < x.rows(); ++r) {
      const float lx = past(r, past.cols() - 2), ly = past(r, past.cols() - 1);
      for (Index k = 0; k < x.cols(); k += 2) {
        x(r, k) -= lx;
        x(r, k + 1) -= ly;
      }
    }
  }
  return x;
}

MatrixD ShiftTargets(const Matrix& past, const Matrix& future, bool relative, double sign) {
  MatrixD y = future.cast<double>();
  if (relative) {
    for (Index r = 0; r < y.rows(); ++r) {
      const double lx = past(r, past.cols() - 2), ly = past(r, past.cols() - 1);
      for (Index k = 0; k < y.cols(); k += 2) {
        y(r, k) += sign * lx;
        y(r, k + 1) += sign * ly;
      }
    }
  }
  return y;
}

// Ridge features and targets: the past relative to its last position; future minus constant velocity.
MatrixD RidgeInputs(const Matrix& past) { return RegressorInputs(past, true).cast<double>(); }
MatrixD RidgeTargets(const Matrix& past, const Matrix& future) {
  return (future - PredictConstantVelocity(past, static_cast<uint32_t>(future.cols() / 2))).cast<double>();
}

double MseOf(const Matrix& a, const Matrix& b) {
  return (a - b).cast<double>().squaredNorm() / static_cast<double>(a.size());
}

}  // namespace

void Baselines::Fit(const Matrix& past, const Matrix& future, bool relative_fit, const Matrix& val_past,
                    const Matrix& val_future, const std::vector<std::string>& groups) {
  if (!groups.empty() && groups.size() != static_cast<size_t>(past.rows())) {
    throw std::runtime_error("baselines: one group (sequence) per training window expected");
  }
  alpha = static_cast<uint32_t>(past.cols() / 2);
  horizon = static_cast<uint32_t>(future.cols() / 2);
  relative = relative_fit;
  fit_seconds.clear();
  const BaselineData d{past, future, val_past, val_future, groups};
  for (const Method& m : Methods()) {
    if (m.kind != MethodKind::kBaseline || m.baseline->fit == nullptr) continue;
    const auto t0 = std::chrono::steady_clock::now();
    m.baseline->fit(*this, d);
    fit_seconds[m.name] = Seconds(t0);
  }
}

void Baselines::FitLinear(const BaselineData& d) {
  linear.Fit(RegressorInputs(d.past, relative).cast<double>(), ShiftTargets(d.past, d.future, relative, -1.0));
}

void Baselines::FitTree(const BaselineData& d) {
  tree.Fit(RegressorInputs(d.past, relative), ShiftTargets(d.past, d.future, relative, -1.0));
}

void Baselines::FitKalmanNoise(const BaselineData& d) {
  Matrix series(d.past.rows(), d.past.cols() + d.future.cols());
  series << d.past, d.future;
  kalman = FitKalman(series);
}

void Baselines::FitRidge(const BaselineData& d) {
  const MatrixD rx = RidgeInputs(d.past), ry = RidgeTargets(d.past, d.future);
  const std::set<std::string> distinct(d.groups.begin(), d.groups.end());
  if (distinct.size() >= 2) {
    ridge_selection = ChooseRidgeByGroupedCv(rx, ry, d.groups);
  } else {
    // One training sequence (or none named): no grouped folds to hold out; the validation windows.
    RidgeSelection sel;
    sel.why = d.groups.empty() ? "the training windows' sequences were not given"
                               : "the training windows come from one sequence";
    const Matrix base = PredictConstantVelocity(d.val_past, horizon);
    const MatrixD vx = RidgeInputs(d.val_past);
    double best = INFINITY;
    for (int e = -8; e <= 28; ++e) {
      const double lambda = std::pow(10.0, e / 4.0);
      ridge.Fit(rx, ry, lambda);
      const double mse = MseOf(base + ridge.Predict(vx).cast<float>(), d.val_future);
      sel.grid.push_back(lambda);
      sel.score.push_back(mse);
      if (mse < best) best = mse, sel.lambda = lambda;
    }
    sel.at_edge = sel.lambda == sel.grid.front() || sel.lambda == sel.grid.back();
    ridge_selection = sel;
  }
  ridge.Fit(rx, ry, ridge_selection.lambda);
}

uint32_t Baselines::BestSmoothingSpan(const BaselineData& d, uint32_t degree) const {
  uint32_t best_s = degree + 1;
  double best = INFINITY;
  for (uint32_t sp : {2u, 3u, 4u, 5u, 6u, 8u, 10u, 12u, 16u, 20u, 25u, 32u, 50u}) {
    if (sp <= degree || sp > alpha) continue;
    const double mse = MseOf(PredictPolynomial(d.past, horizon, degree, sp), d.future);
    if (mse < best) best = mse, best_s = sp;
  }
  return best_s;
}

Matrix Baselines::PredictLinear(const Matrix& past) const {
  const MatrixD y = linear.Predict(RegressorInputs(past, relative).cast<double>());
  return ShiftTargets(past, y.cast<float>(), relative, +1.0).cast<float>();
}

Matrix Baselines::PredictTree(const Matrix& past) const {
  const MatrixD y = tree.Predict(RegressorInputs(past, relative));
  return ShiftTargets(past, y.cast<float>(), relative, +1.0).cast<float>();
}

Matrix Baselines::PredictRidge(const Matrix& past) const {
  return PredictConstantVelocity(past, horizon) + ridge.Predict(RidgeInputs(past)).cast<float>();
}

std::vector<std::string> BaselineNames() {
  std::vector<std::string> names;
  for (const Method& m : Methods()) {
    if (m.kind == MethodKind::kBaseline) names.push_back(m.name);
  }
  return names;
}

Matrix Baselines::Predict(const std::string& name, const Matrix& past) const {
  const Method* m = FindMethod(name);
  if (m == nullptr || m->kind != MethodKind::kBaseline) throw std::runtime_error("unknown baseline '" + name + "'");
  if (past.cols() != 2 * static_cast<Index>(alpha)) {
    throw std::runtime_error(name + ": expected " + std::to_string(alpha) + " past steps");
  }
  return m->baseline->predict(*this, past);
}

nlohmann::json Baselines::ToJson() const {
  nlohmann::json j;
  j["format"] = "trajcast-baselines";
  j["version"] = 1;
  j["alpha"] = alpha;
  j["horizon"] = horizon;
  j["relative"] = relative;
  std::vector<double> w(linear.weights.data(), linear.weights.data() + linear.weights.size());
  j["linear_regression"] = {{"inputs", linear.weights.rows()}, {"outputs", linear.weights.cols()},
                            {"weights", w}, {"bias", linear.bias}};
  nlohmann::json nodes = nlohmann::json::array();
  for (const auto& n : tree.nodes) nodes.push_back({n.feature, n.threshold, n.left, n.right, n.value});
  std::vector<double> v(tree.values.data(), tree.values.data() + tree.values.size());
  j["decision_tree"] = {{"nodes", nodes}, {"outputs", tree.values.cols()}, {"values", v},
                        {"leaves", tree.leaves()}, {"depth", tree.depth()}};
  j["kalman"] = {{"q", kalman.q}, {"r", kalman.r}, {"log_likelihood", kalman.log_likelihood}};
  std::vector<double> rw(ridge.weights.data(), ridge.weights.data() + ridge.weights.size());
  j["ridge_cv_residual"] = {{"lambda", ridge.lambda}, {"inputs", ridge.weights.rows()},
                            {"outputs", ridge.weights.cols()}, {"weights", rw}, {"bias", ridge.bias},
                            {"selection", ridge_selection.ToJson()}};
  j["smoothed_cv"] = {{"span", smoothed_cv_span}};
  j["smoothed_ca"] = {{"span", smoothed_ca_span}};
  j["fit_seconds"] = fit_seconds;
  return j;
}

Baselines Baselines::FromJson(const nlohmann::json& j) {
  try {
    if (j.at("format") != "trajcast-baselines" || j.at("version") != 1) {
      throw std::runtime_error("not a trajcast baselines file (version 1)");
    }
    Baselines b;
    b.alpha = j.at("alpha");
    b.horizon = j.at("horizon");
    b.relative = j.at("relative");
    const auto& lr = j.at("linear_regression");
    const Index in = lr.at("inputs"), out = lr.at("outputs");
    const std::vector<double> w = lr.at("weights");
    if (static_cast<Index>(w.size()) != in * out) throw std::runtime_error("linear_regression.weights size");
    b.linear.weights = Eigen::Map<const MatrixD>(w.data(), in, out);
    b.linear.bias = lr.at("bias").get<std::vector<double>>();
    if (static_cast<Index>(b.linear.bias.size()) != out) throw std::runtime_error("linear_regression.bias size");
    const auto& dt = j.at("decision_tree");
    const Index outputs = dt.at("outputs");
    const std::vector<double> v = dt.at("values");
    if (outputs <= 0 || v.size() % static_cast<size_t>(outputs) != 0) throw std::runtime_error("decision_tree.values size");
    b.tree.values = Eigen::Map<const MatrixD>(v.data(), static_cast<Index>(v.size()) / outputs, outputs);
    for (const auto& n : dt.at("nodes")) {
      DecisionTree::Node node;
      node.feature = n.at(0);
      node.threshold = n.at(1);
      node.left = n.at(2);
      node.right = n.at(3);
      node.value = n.at(4);
      b.tree.nodes.push_back(node);
    }
    const int32_t nn = static_cast<int32_t>(b.tree.nodes.size());
    for (const auto& n : b.tree.nodes) {
      const bool bad = n.feature >= 0 ? (n.left <= 0 || n.left >= nn || n.right <= 0 || n.right >= nn)
                                      : (n.value < 0 || n.value >= b.tree.values.rows());
      if (bad) throw std::runtime_error("decision_tree: node index out of range");
    }
    if (nn == 0) throw std::runtime_error("decision_tree: no nodes");
    const auto& k = j.at("kalman");
    b.kalman.q = k.at("q");
    b.kalman.r = k.at("r");
    b.kalman.log_likelihood = k.at("log_likelihood");
    const auto& rr = j.at("ridge_cv_residual");
    const Index rin = rr.at("inputs"), rout = rr.at("outputs");
    const std::vector<double> rw = rr.at("weights");
    if (static_cast<Index>(rw.size()) != rin * rout) throw std::runtime_error("ridge_cv_residual.weights size");
    b.ridge.weights = Eigen::Map<const MatrixD>(rw.data(), rin, rout);
    b.ridge.bias = rr.at("bias").get<std::vector<double>>();
    b.ridge.lambda = rr.at("lambda");
    b.ridge_selection.lambda = b.ridge.lambda;
    if (rr.contains("selection")) {  // older files: none
      const auto& sel = rr.at("selection");
      b.ridge_selection.method = sel.at("method");
      b.ridge_selection.inner_folds = sel.at("inner_folds");
      b.ridge_selection.groups = sel.at("groups");
      b.ridge_selection.extended = sel.at("grid_extended");
      b.ridge_selection.at_edge = sel.at("at_grid_edge");
      b.ridge_selection.why = sel.value("why", std::string());
    }
    if (static_cast<Index>(b.ridge.bias.size()) != rout) throw std::runtime_error("ridge_cv_residual.bias size");
    b.smoothed_cv_span = j.at("smoothed_cv").at("span");
    b.smoothed_ca_span = j.at("smoothed_ca").at("span");
    return b;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("baselines: ") + e.what());
  }
}

}  // namespace trajcast::train
