#include "toolchain/train/methods.h"

#include <algorithm>
#include <stdexcept>

#include "toolchain/train/baselines.h"

namespace trajcast::train {
namespace {

using Json = nlohmann::json;

// ---- how each baseline is fitted, run and shown (BaselineOps: fit, predict, fitted)
const BaselineOps kMean{
    nullptr, [](const Baselines& b, const Matrix& p) { return PredictMean(p, b.horizon); }, nullptr};
const BaselineOps kLastValue{
    nullptr, [](const Baselines& b, const Matrix& p) { return PredictLastValue(p, b.horizon); }, nullptr};
const BaselineOps kLinear{[](Baselines& b, const BaselineData& d) { b.FitLinear(d); },
                          [](const Baselines& b, const Matrix& p) { return b.PredictLinear(p); }, nullptr};
const BaselineOps kTree{[](Baselines& b, const BaselineData& d) { b.FitTree(d); },
                        [](const Baselines& b, const Matrix& p) { return b.PredictTree(p); },
                        [](const Baselines& b) { return Json{{"leaves", b.tree.leaves()}, {"depth", b.tree.depth()}}; }};
const BaselineOps kConstantVelocity{
    nullptr, [](const Baselines& b, const Matrix& p) { return PredictConstantVelocity(p, b.horizon); }, nullptr};
const BaselineOps kConstantAcceleration{
    nullptr, [](const Baselines& b, const Matrix& p) { return PredictConstantAcceleration(p, b.horizon); }, nullptr};
const BaselineOps kKalman{[](Baselines& b, const BaselineData& d) { b.FitKalmanNoise(d); },
                          [](const Baselines& b, const Matrix& p) { return PredictKalman(b.kalman, p, b.horizon); },
                          [](const Baselines& b) { return Json{{"q", b.kalman.q}, {"r", b.kalman.r}}; }};
const BaselineOps kRidge{[](Baselines& b, const BaselineData& d) { b.FitRidge(d); },
                         [](const Baselines& b, const Matrix& p) { return b.PredictRidge(p); },
                         [](const Baselines& b) {
                           return Json{{"lambda", b.ridge.lambda}, {"lambda_selection", b.ridge_selection.ToJson()}};
                         }};
const BaselineOps kSmoothedCv{
    [](Baselines& b, const BaselineData& d) { b.smoothed_cv_span = b.BestSmoothingSpan(d, 1); },
    [](const Baselines& b, const Matrix& p) { return PredictPolynomial(p, b.horizon, 1, b.smoothed_cv_span); },
    [](const Baselines& b) { return Json{{"span", b.smoothed_cv_span}}; }};
const BaselineOps kSmoothedCa{
    [](Baselines& b, const BaselineData& d) { b.smoothed_ca_span = b.BestSmoothingSpan(d, 2); },
    [](const Baselines& b, const Matrix& p) { return PredictPolynomial(p, b.horizon, 2, b.smoothed_ca_span); },
    [](const Baselines& b) { return Json{{"span", b.smoothed_ca_span}}; }};

Method Baseline(const char* name, const char* label, const char* paper_mse, int paper_row, const BaselineOps& ops) {
  return {name, MethodKind::kBaseline, label, paper_mse, paper_row, nullptr, &ops};
}
Method Cnn(const char* name, const char* label, const char* paper_mse, int paper_row, Strategy s,
           const char* paper_note = nullptr, bool paper_config = false) {
  return {name, MethodKind::kCnn, label, paper_mse, paper_row, paper_note, nullptr, s, paper_config};
}

}  // namespace

// The paper's values: PAPER.md / paper.tex, Table 2 (test MSE, px^2). Its "independent CNN" row
// printed the SUM of its five block MSEs (15,181.55); the mean of those blocks, comparable to the
// other rows, is 3,036.31.
const std::vector<Method>& Methods() {
  static const std::vector<Method> methods{
      Baseline("mean", "Mean", "7259.255", 4, kMean),
      Baseline("last_value", "Last value", "23511.61", 2, kLastValue),
      Baseline("linear_regression", "Linear regression", "19600.36", 3, kLinear),
      Baseline("decision_tree", "Decision tree", "39516.815", 1, kTree),
      Baseline("constant_velocity", "Constant velocity", nullptr, 0, kConstantVelocity),
      Baseline("constant_acceleration", "Constant acceleration", nullptr, 0, kConstantAcceleration),
      Baseline("kalman", "Kalman filter, CV", nullptr, 0, kKalman),
      Baseline("ridge_cv_residual", "Ridge on the CV residual", nullptr, 0, kRidge),
      Baseline("smoothed_cv", "Smoothed constant velocity", nullptr, 0, kSmoothedCv),
      Baseline("smoothed_ca", "Smoothed constant acceleration", nullptr, 0, kSmoothedCa),
      Cnn("cnn_joint", "Joint CNN", "3393.64", 6, Strategy::kJoint),
      Cnn("cnn_independent", "Independent CNN (mean of its blocks)", "3036.31 (its 5 blocks' mean)", 5,
          Strategy::kIndependent),
      Cnn("cnn_iterative", "Iterative CNN", nullptr, 7, Strategy::kIterative, "paper: not trained"),
      Cnn("cnn_joint_paper", "Joint CNN, paper's configuration", nullptr, 0, Strategy::kJoint,
          "our run of it; the paper's number is the Joint CNN's", true)};
  return methods;
}

const Method* FindMethod(const std::string& name) {
  for (const Method& m : Methods()) {
    if (name == m.name) return &m;
  }
  return nullptr;
}

const Method& CnnMethod(Strategy s) {
  for (const Method& m : Methods()) {
    if (m.kind == MethodKind::kCnn && m.strategy == s && !m.paper_config) return m;
  }
  throw std::logic_error("no CNN method for the strategy");
}

const Method& PaperCnnMethod() {
  for (const Method& m : Methods()) {
    if (m.kind == MethodKind::kCnn && m.paper_config) return m;
  }
  throw std::logic_error("no CNN method in the paper's configuration");
}

std::string BestMemberMethod(const std::string& cnn_method) { return cnn_method + "_best_member"; }

std::vector<std::string> ReportOrder(const std::vector<std::string>& names) {
  std::vector<std::string> out;
  for (const Method& m : Methods()) {
    if (std::find(names.begin(), names.end(), m.name) != names.end()) out.push_back(m.name);
  }
  for (const std::string& n : names) {
    if (FindMethod(n) == nullptr && std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
  }
  return out;
}

std::vector<std::string> PaperOrder(const std::vector<std::string>& names) {
  std::vector<std::string> out = ReportOrder(names);
  auto row = [](const std::string& n) {
    const Method* m = FindMethod(n);
    return m != nullptr && m->paper_row > 0 ? m->paper_row : 1 << 30;
  };
  std::stable_sort(out.begin(), out.end(), [&](const std::string& a, const std::string& b) { return row(a) < row(b); });
  return out;
}

}  // namespace trajcast::train
