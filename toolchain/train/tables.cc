#include <cmath>
#include <cstdio>
#include <ostream>

#include "toolchain/train/run.h"
#include "toolchain/train/run_internal.h"

// Method order, metrics as JSON, the report's summary fields and the printed tables.
namespace trajcast::train {

using internal::Json;

namespace internal {

std::string BlockLabel(uint32_t alpha, uint32_t first, uint32_t last) {
  return "t" + std::to_string(alpha + first) + "-" + std::to_string(alpha + last);
}

std::vector<std::string> BlockLabels(uint32_t alpha, uint32_t horizon, uint32_t block) {
  std::vector<std::string> out;
  for (uint32_t f = 0; f < horizon; f += block) out.push_back(BlockLabel(alpha, f, std::min(horizon, f + block)));
  return out;
}

Json MethodJson(const Evaluated& e) {
  Json j = MetricsToJson(e.metrics);
  j["seconds"] = e.seconds;
  return j;
}

void FinishReport(Json* report, const std::map<std::string, Evaluated>& results) {
  std::string best;
  double best_mse = INFINITY;
  for (const auto& [name, e] : results) {
    if (e.metrics.mse < best_mse) {
      best_mse = e.metrics.mse;
      best = name;
    }
  }
  (*report)["best_method"] = best;
  if (report->at("methods").contains("cnn_independent")) {
    double sum = 0;
    for (const auto& b : report->at("methods").at("cnn_independent").at("block_mse")) sum += b.get<double>();
    (*report)["methods"]["cnn_independent"]["block_mse_sum"] = sum;
  }
}

}  // namespace internal

const std::vector<std::string>& MethodOrder() {
  static const std::vector<std::string> order{"mean", "last_value", "linear_regression", "decision_tree",
                                              "constant_velocity", "constant_acceleration", "kalman",
                                              "ridge_cv_residual", "smoothed_cv", "smoothed_ca",
                                              "cnn_joint", "cnn_independent", "cnn_iterative", "cnn_joint_paper"};
  return order;
}

Json MetricsToJson(const Metrics& m) {
  return {{"mse", m.mse}, {"ade", m.ade}, {"fde", m.fde}, {"per_step_rmse", m.per_step_rmse},
          {"block_mse", m.block_mse}, {"median_displacement", m.median_displacement},
          {"p90_displacement", m.p90_displacement}, {"windows", m.windows}};
}

void PrintTables(const Json& report, std::ostream& out) {
  const Json& methods = report.at("methods");
  const auto labels = report.at("blocks").get<std::vector<std::string>>();
  char buf[256];
  out << "\nTable 1: test MSE (px^2) per horizon block (the paper printed the independent CNN's row)\n";
  std::snprintf(buf, sizeof buf, "%-24s", "method");
  out << buf;
  for (const auto& l : labels) {
    std::snprintf(buf, sizeof buf, "%12s", l.c_str());
    out << buf;
  }
  out << "\n";
  std::vector<std::string> t1{"cnn_independent"};
  for (const auto& n : MethodOrder()) {
    if (n != "cnn_independent") t1.push_back(n);
  }
  for (const auto& name : t1) {
    if (!methods.contains(name)) continue;
    std::snprintf(buf, sizeof buf, "%-24s", name.c_str());
    out << buf;
    for (const auto& v : methods.at(name).at("block_mse")) {
      std::snprintf(buf, sizeof buf, "%12.1f", v.get<double>());
      out << buf;
    }
    out << "\n";
  }
  out << "\nTable 2: test MSE (px^2, mean over x, y and all " << methods.begin()->at("per_step_rmse").size()
      << " future steps) on " << report.at("counts").at("test") << " windows; ADE/FDE/median/p90 in px\n";
  std::snprintf(buf, sizeof buf, "%-40s %12s %9s %9s %9s %9s\n", "method", "MSE", "ADE", "FDE", "median", "p90");
  out << buf;
  // The paper's rows first, in its order, then ours.
  const std::vector<std::pair<std::string, std::string>> rows{
      {"decision_tree", "Decision tree"},       {"last_value", "Last value"},
      {"linear_regression", "Linear regression"}, {"mean", "Mean"},
      {"cnn_independent", "Independent CNN (mean of blocks)"}, {"cnn_joint", "Joint CNN"},
      {"constant_velocity", "+ Constant velocity"}, {"constant_acceleration", "+ Constant acceleration"},
      {"kalman", "+ Kalman filter (CV)"},         {"cnn_iterative", "+ Iterative CNN"},
      {"ridge_cv_residual", "+ Ridge on the CV residual"}, {"smoothed_cv", "+ Smoothed constant velocity"},
      {"smoothed_ca", "+ Smoothed constant acceleration"}, {"cnn_joint_paper", "Joint CNN, paper's configuration"}};
  for (const auto& [key, label] : rows) {
    if (!methods.contains(key)) continue;
    const Json& m = methods.at(key);
    std::snprintf(buf, sizeof buf, "%-40s %12.1f %9.2f %9.2f %9.2f %9.2f\n", label.c_str(), m.at("mse").get<double>(),
                  m.at("ade").get<double>(), m.at("fde").get<double>(), m.at("median_displacement").get<double>(),
                  m.at("p90_displacement").get<double>());
    out << buf;
    if (key == "cnn_independent" && m.contains("block_mse_sum")) {
      std::snprintf(buf, sizeof buf, "%-40s %12.1f\n", "  (sum of its blocks, as the paper printed)",
                    m.at("block_mse_sum").get<double>());
      out << buf;
    }
  }
  out << "best by MSE: " << report.value("best_method", std::string("?")) << "\n";
}

}  // namespace trajcast::train
