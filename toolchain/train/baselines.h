// Non-neural forecasters: the paper's baselines (mean, last value, linear regression, decision
// tree) and the physical ones it lacks (constant velocity, constant acceleration, Kalman filter).
//
// Every forecaster maps past [n][2*alpha] pixels to future [n][2*horizon] pixels (dataset.h).
// The learned regressors (linear regression, tree) are fitted either on raw pixels (relative =
// false, the paper) or translation-invariantly on positions relative to the last past position
// (relative = true: inputs p - last, targets future - last, prediction + last), matching the CNN's
// --normalize setting.
#ifndef TRAJCAST_TOOLCHAIN_TRAIN_BASELINES_H_
#define TRAJCAST_TOOLCHAIN_TRAIN_BASELINES_H_

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "toolchain/train/dataset.h"

namespace trajcast::train {

// ---- parameter-free ----
Matrix PredictMean(const Matrix& past, uint32_t horizon);          // mean of the past, repeated
Matrix PredictLastValue(const Matrix& past, uint32_t horizon);     // last position, repeated
// v = p[-1] - p[-2]; p(k) = p[-1] + k v. Exact on constant-velocity motion.
Matrix PredictConstantVelocity(const Matrix& past, uint32_t horizon);
// v = p[-1] - p[-2], a = p[-1] - 2 p[-2] + p[-3]; p(k) = p[-1] + k v + k (k+1) / 2 a.
// Exact on positions quadratic in time. Needs alpha >= 3 (falls back to velocity otherwise).
Matrix PredictConstantAcceleration(const Matrix& past, uint32_t horizon);

// Smoothed extrapolation: per axis, a least-squares polynomial of `degree` (1: velocity, 2:
// acceleration) in time over the last `span` past steps (span > degree), evaluated at the future
// steps. degree 2 with span 3 is constant acceleration, degree 1 with span 2 constant velocity.
Matrix PredictPolynomial(const Matrix& past, uint32_t horizon, uint32_t degree, uint32_t span);

// ---- least squares: Y = X W + b, minimum-norm solution on centred data (as scikit-learn's
// LinearRegression / scipy lstsq), computed in double with a complete orthogonal decomposition,
// so rank-deficient inputs (e.g. the always-zero last relative position) are fine.
struct LinearRegression {
  MatrixD weights;             // [inputs][outputs]
  std::vector<double> bias;    // [outputs]
  void Fit(const MatrixD& x, const MatrixD& y);
  MatrixD Predict(const MatrixD& x) const;
};

// ---- ridge regression (scikit-learn Ridge with fit_intercept): on centred data,
// W = (Xc' Xc + lambda I)^-1 Xc' Yc, b = mean(Y) - mean(X) W; the intercept is not penalised.
struct RidgeRegression {
  double lambda = 1;
  MatrixD weights;           // [inputs][outputs]
  std::vector<double> bias;  // [outputs]
  void Fit(const MatrixD& x, const MatrixD& y, double penalty);
  MatrixD Predict(const MatrixD& x) const;
};

// ---- the ridge penalty by cross-validation grouped by sequence (scikit-learn's GroupKFold and
// GridSearchCV with Ridge and neg_mean_squared_error): the training windows' sequences dealt into
// K = min(max_folds, sequences) inner folds as GroupKFold does (largest sequence first, ties in
// name order, each to the fold holding fewest windows); for every lambda of the log10 grid
// 1e-2..1e7 (quarter decades) the mean over inner folds of the held-out MSE (mean over windows and
// outputs); the lowest mean wins (ties: the smaller lambda). A choice at the grid's upper or lower
// edge extends the grid there by two decades at a time, up to 1e12 and down to 1e-6; still at the
// edge there, at_edge is set and report.json and the tables say so.
struct RidgeSelection {
  std::string method = "validation";  // "grouped_cv" or "validation" (the validation windows' MSE)
  std::string why;                    // when "validation": why not grouped_cv
  uint32_t inner_folds = 0, groups = 0;
  std::vector<double> grid, score;    // lambdas tried (increasing) and their CV (or validation) MSE
  double lambda = 1;
  bool extended = false, at_edge = false;
  nlohmann::json ToJson() const;      // without the grid and scores: "lambda", "method", ... , "grid_lo", "grid_hi"
};
// GroupKFold's assignment: the inner fold of every window (0..k-1). Throws when k < 2 or k > groups.
std::vector<uint32_t> GroupKFoldAssign(const std::vector<std::string>& groups, uint32_t k);
// The grouped cross-validation above on ridge inputs x and targets y (one group per row).
RidgeSelection ChooseRidgeByGroupedCv(const MatrixD& x, const MatrixD& y, const std::vector<std::string>& groups,
                                      uint32_t max_folds = 5);

// ---- CART regression tree (scikit-learn DecisionTreeRegressor semantics with its defaults:
// criterion squared_error averaged over outputs, min_samples_split = 2, min_samples_leaf = 1,
// no depth limit): nodes split while they hold at least 2 samples with non-zero impurity and
// some feature takes distinct values; the best split maximises the impurity decrease over every
// feature and every midpoint between consecutive distinct values (features whose values differ by
// at most 1e-7 are not split, as scikit-learn). Ties go to the lowest feature index (scikit-learn
// visits features in a random order, so tied splits may pick a different threshold there).
// Inputs are compared as float, thresholds are midpoints in double, as scikit-learn.
struct DecisionTree {
  struct Node {
    int32_t feature = -1;  // -1: leaf
    double threshold = 0;  // go left when x[feature] <= threshold
    int32_t left = -1, right = -1;
    int32_t value = -1;    // leaf: row of values
  };
  std::vector<Node> nodes;  // nodes[0] is the root
  MatrixD values;           // [leaves][outputs]
  void Fit(const Matrix& x, const MatrixD& y);
  MatrixD Predict(const Matrix& x) const;
  size_t leaves() const { return static_cast<size_t>(values.rows()); }
  size_t depth() const;
};

// ---- Kalman filter, one per axis, constant-velocity state (position, velocity), dt = 1 step:
//   F = [1 1; 0 1], H = [1 0], Q = q [1/3 1/2; 1/2 1] (white-noise acceleration), R = r.
// Started from the first two observations (x = z1, v = z1 - z0, P = [r r; r 2r]), updated with
// the rest of the past, then extrapolated. q and r per axis are fitted on the training windows by
// maximising the Gaussian innovation log-likelihood over all their steps (a log10 grid from 1e-4
// to 1e4, quarter decades, then a finer grid around the best point).
struct KalmanParams {
  std::array<double, 2> q{1, 1}, r{1, 1};
  std::array<double, 2> log_likelihood{0, 0};  // per axis, at the fitted (q, r)
};
// series [n][2*T] pixels (T >= 3): the training windows' full trajectories.
KalmanParams FitKalman(const Matrix& series);
// Innovation log-likelihood of one axis for the given noise (tests and the grid search use it).
double KalmanLogLikelihood(const Matrix& series, int axis, double q, double r);
Matrix PredictKalman(const KalmanParams& p, const Matrix& past, uint32_t horizon);

// ---- all baselines of a run, fitted and saved together (DIR/baselines.json) ----
// The training windows' past [n][2*alpha] and future [n][2*horizon] pixels, and the validation
// windows' (the ridge penalty is chosen on them).
struct BaselineData {
  const Matrix& past;
  const Matrix& future;
  const Matrix& val_past;
  const Matrix& val_future;
  const std::vector<std::string>& groups;  // the training windows' sequences (empty: unknown)
};

struct Baselines {
  uint32_t alpha = 0, horizon = 0;
  bool relative = true;  // how linear regression and the tree were fitted
  LinearRegression linear;
  DecisionTree tree;
  KalmanParams kalman;
  // Strong versions beside the paper's: ridge on the residual to constant velocity (inputs the
  // past relative to its last position, targets future - constant velocity), its penalty chosen
  // by cross-validation grouped by sequence on the training windows (ChooseRidgeByGroupedCv; on
  // the validation windows only when the training windows come from one sequence or their
  // sequences are not given); and the smoothed constant acceleration / velocity, their spans
  // chosen on the training windows.
  RidgeRegression ridge;
  RidgeSelection ridge_selection;
  uint32_t smoothed_ca_span = 3, smoothed_cv_span = 2;
  std::map<std::string, double> fit_seconds;  // method name -> its fit's wall time (fitted ones only)

  // Fits every baseline of the method table (methods.h) that has parameters.
  // groups: the training windows' sequences, one per row of past (empty: the ridge penalty is
  // chosen on the validation windows).
  void Fit(const Matrix& past, const Matrix& future, bool relative_fit, const Matrix& val_past,
           const Matrix& val_future, const std::vector<std::string>& groups = {});
  // The forecast of the baseline `name` (a kBaseline entry of the method table) from past
  // [n][2*alpha]; throws on another name or width.
  Matrix Predict(const std::string& name, const Matrix& past) const;

  // One baseline's fit and forecast (the method table's entries call these).
  void FitLinear(const BaselineData& d);
  void FitTree(const BaselineData& d);
  void FitKalmanNoise(const BaselineData& d);
  void FitRidge(const BaselineData& d);
  // The span of the smoothed extrapolation of `degree` with the lowest training MSE.
  uint32_t BestSmoothingSpan(const BaselineData& d, uint32_t degree) const;
  Matrix PredictLinear(const Matrix& past) const;
  Matrix PredictTree(const Matrix& past) const;
  Matrix PredictRidge(const Matrix& past) const;

  nlohmann::json ToJson() const;
  static Baselines FromJson(const nlohmann::json& j);  // throws on missing or malformed fields
};

// How the method table (methods.h) fits and runs one baseline.
struct BaselineOps {
  void (*fit)(Baselines&, const BaselineData&);  // nullptr: parameter-free
  Matrix (*predict)(const Baselines&, const Matrix& past);
  // What report.json shows of the fitted baseline beside its metrics (nullptr: nothing).
  nlohmann::json (*fitted)(const Baselines&);
};

// The kBaseline entries of the method table, in its order.
std::vector<std::string> BaselineNames();

}  // namespace trajcast::train

#endif  // TRAJCAST_TOOLCHAIN_TRAIN_BASELINES_H_
