#include <cmath>
#include <cstdio>
#include <ostream>

#include "toolchain/train/methods.h"
#include "toolchain/train/run.h"
#include "toolchain/train/run_internal.h"

// Metrics as JSON, the report's summary fields and the printed tables.
namespace trajcast::train {

using internal::Json;
using internal::MethodNames;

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
  const std::string independent = CnnMethod(Strategy::kIndependent).name;
  if (report->at("methods").contains(independent)) {
    double sum = 0;
    for (const auto& b : report->at("methods").at(independent).at("block_mse")) sum += b.get<double>();
    (*report)["methods"][independent]["block_mse_sum"] = sum;
  }
}

Json RankingJson(size_t windows, size_t sequences) {
  const bool rankable = windows >= kRankMinWindows && sequences >= kRankMinSequences;
  std::string reason;
  if (!rankable) {
    reason = "only " + std::to_string(windows) + (windows == 1 ? " test window" : " test windows") + " from " +
             std::to_string(sequences) + (sequences == 1 ? " sequence" : " sequences") + "; ranking methods needs at least " +
             std::to_string(kRankMinWindows) + " windows from at least " + std::to_string(kRankMinSequences) +
             " sequences (add clips, or use --folds)";
  }
  return {{"rankable", rankable},
          {"rule", "methods are ranked only on at least " + std::to_string(kRankMinWindows) + " test windows from at least " +
                       std::to_string(kRankMinSequences) + " sequences"},
          {"reason", reason}};
}

void SetTableRanking(Json* table) {
  (*table)["ranking"] = RankingJson(table->at("windows").get<size_t>(), table->at("sequences").get<size_t>());
}

void SetRanking(Json* report, const Json& table) { (*report)["ranking"] = table.at("ranking"); }

std::vector<std::string> MethodNames(const Json& report) {
  std::vector<std::string> names;
  for (const auto& [name, m] : report.at("methods").items()) names.push_back(name);
  return names;
}

}  // namespace internal

Json MetricsToJson(const Metrics& m) {
  return {{"mse", m.mse}, {"ade", m.ade}, {"fde", m.fde}, {"per_step_rmse", m.per_step_rmse},
          {"block_mse", m.block_mse}, {"median_displacement", m.median_displacement},
          {"p90_displacement", m.p90_displacement}, {"windows", m.windows}};
}

void PrintTables(const Json& report, std::ostream& out) {
  const Json& methods = report.at("methods");
  const auto labels = report.at("blocks").get<std::vector<std::string>>();
  char buf[256];
  if (report.contains("ranking") && !report.at("ranking").at("rankable").get<bool>()) {
    out << "\nNote: too small to rank methods: " << report.at("ranking").at("reason").get<std::string>()
        << "; the tables below report means, not a ranking.\n";
  }
  out << "\nTable 1: test MSE (px^2) per horizon block (the paper printed the independent CNN's row)\n";
  std::snprintf(buf, sizeof buf, "%-24s", "method");
  out << buf;
  for (const auto& l : labels) {
    std::snprintf(buf, sizeof buf, "%12s", l.c_str());
    out << buf;
  }
  out << "\n";
  // The paper printed the independent CNN's row.
  const std::string independent = CnnMethod(Strategy::kIndependent).name;
  std::vector<std::string> t1{independent};
  for (const auto& n : ReportOrder(MethodNames(report))) {
    if (n != independent) t1.push_back(n);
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
      << " future steps) on " << report.at("counts").at("test") << " windows; ADE/FDE/median/p90 in px";
  const Json* split = report.contains("split") ? &report.at("split") : nullptr;
  if (split && split->value("repeats", 1u) > 1) {
    out << "; repeat 1 of " << split->at("repeats").get<uint32_t>() << " (every repeat: the summary below)";
  }
  out << "\n";
  std::snprintf(buf, sizeof buf, "%-40s %12s %9s %9s %9s %9s\n", "method", "MSE", "ADE", "FDE", "median", "p90");
  out << buf;
  // The paper's rows first, in its order, then ours (marked +).
  for (const auto& key : PaperOrder(MethodNames(report))) {
    const Method* method = FindMethod(key);
    const std::string label = method == nullptr ? "+ " + key
                              : method->paper_mse ? method->label : std::string("+ ") + method->label;
    const Json& m = methods.at(key);
    std::snprintf(buf, sizeof buf, "%-40s %12.1f %9.2f %9.2f %9.2f %9.2f\n", label.c_str(), m.at("mse").get<double>(),
                  m.at("ade").get<double>(), m.at("fde").get<double>(), m.at("median_displacement").get<double>(),
                  m.at("p90_displacement").get<double>());
    out << buf;
    if (key == independent && m.contains("block_mse_sum")) {
      std::snprintf(buf, sizeof buf, "%-40s %12.1f\n", "  (sum of its blocks, as the paper printed)",
                    m.at("block_mse_sum").get<double>());
      out << buf;
    }
  }
  const Json* sel = methods.contains("ridge_cv_residual") && methods.at("ridge_cv_residual").contains("lambda_selection")
                        ? &methods.at("ridge_cv_residual").at("lambda_selection") : nullptr;
  if (sel != nullptr) {
    out << "ridge_cv_residual: lambda " << sel->at("lambda").get<double>() << " chosen by "
        << (sel->at("method") == "grouped_cv" ? "cross-validation grouped by sequence on the training windows ("
                                                  + std::to_string(sel->at("inner_folds").get<uint32_t>()) + " folds)"
                                              : "the validation windows (" + sel->value("why", std::string()) + ")");
    if (sel->at("at_grid_edge").get<bool>()) out << "; at the grid's edge (" << sel->at("grid_lo").get<double>() << ".." << sel->at("grid_hi").get<double>() << "): a bound, not a choice";
    out << "\n";
  }
  out << "best by MSE: " << report.value("best_method", std::string("?"));
  if (report.contains("ranking") && !report.at("ranking").at("rankable").get<bool>()) {
    out << " -- not a ranking: " << report.at("ranking").at("reason").get<std::string>();
  }
  out << "\n";
}

}  // namespace trajcast::train
