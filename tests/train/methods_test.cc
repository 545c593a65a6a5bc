// The method table (toolchain/train/methods.h) and what reads it: every baseline fits and
// forecasts through it, and the printed tables and the run's figures show every method a report
// has, including one the table does not name (an ensemble's best member).
#include <doctest/doctest.h>

#include <algorithm>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "toolchain/train/baselines.h"
#include "toolchain/train/methods.h"
#include "toolchain/train/run.h"
#include "toolchain/train/run_internal.h"

namespace tt = trajcast::train;
using nlohmann::json;

namespace {

// Smooth tracks: rows of [x0 y0 x1 y1 ...] over `steps` steps.
tt::Matrix Tracks(int rows, int steps, float seed) {
  tt::Matrix m(rows, 2 * steps);
  for (int r = 0; r < rows; ++r) {
    for (int t = 0; t < steps; ++t) {
      m(r, 2 * t) = 100 + seed * r + (1.5f + 0.1f * r) * t + 0.02f * t * t;
      m(r, 2 * t + 1) = 50 + 2.0f * r - 0.5f * t;
    }
  }
  return m;
}

std::vector<std::string> EveryName() {
  std::vector<std::string> names;
  for (const auto& m : tt::Methods()) names.push_back(m.name);
  names.push_back(tt::BestMemberMethod("cnn_joint"));
  return names;
}

// A report with every method, each with its own MSE.
json ReportOf(const std::vector<std::string>& names) {
  json r = {{"blocks", {"t25-30", "t30-35", "t35-40", "t40-45", "t45-50"}}, {"counts", {{"test", 2}}},
            {"best_method", names.front()}, {"methods", json::object()}};
  double mse = 10;
  for (const auto& n : names) {
    r["methods"][n] = {{"mse", mse += 1}, {"ade", 1.0}, {"fde", 2.0}, {"median_displacement", 1.0},
                       {"p90_displacement", 3.0}, {"per_step_rmse", std::vector<double>(25, 2.0)},
                       {"block_mse", std::vector<double>(5, 4.0)}};
  }
  return r;
}

std::vector<std::string> Labels(const trajcast::plot::Chart& c) {
  std::vector<std::string> out;
  for (const auto& s : c.series) out.push_back(s.label);
  return out;
}

}  // namespace

TEST_SUITE("train.methods") {
  TEST_CASE("the method table names each method once and fits and forecasts every baseline") {
    std::set<std::string> seen;
    for (const auto& m : tt::Methods()) {
      CAPTURE(m.name);
      CHECK(seen.insert(m.name).second);
      CHECK(tt::FindMethod(m.name) == &m);
      CHECK((m.kind == tt::MethodKind::kBaseline) == (m.baseline != nullptr));
      if (m.paper_mse != nullptr) CHECK(m.paper_row > 0);
    }
    CHECK(tt::BestMemberMethod("cnn_joint") == "cnn_joint_best_member");
    CHECK(tt::FindMethod("cnn_joint_best_member") == nullptr);
    for (auto s : {tt::CnnStrategy::kJoint, tt::CnnStrategy::kIndependent, tt::CnnStrategy::kIterative}) {
      CHECK(tt::CnnMethod(s).name == "cnn_" + std::string(tt::StrategyName(s)));
    }
    CHECK(std::string(tt::PaperCnnMethod().name) == "cnn_joint_paper");

    const tt::Matrix train = Tracks(30, 50, 3), val = Tracks(10, 50, 5), test = Tracks(4, 50, 7);
    tt::Baselines b;
    b.Fit(train.leftCols(50), train.rightCols(50), true, val.leftCols(50), val.rightCols(50));
    const std::vector<std::string> baselines = tt::BaselineNames();
    CHECK(baselines.size() == 10);
    for (const auto& name : baselines) {
      CAPTURE(name);
      const tt::Matrix p = b.Predict(name, test.leftCols(50));
      CHECK(p.rows() == 4);
      CHECK(p.cols() == 50);
      CHECK(p.allFinite());
      if (tt::FindMethod(name)->baseline->fit != nullptr) CHECK(b.fit_seconds.count(name) == 1);
    }
    CHECK(b.fit_seconds.size() == 6);  // linear, tree, Kalman, ridge, the two smoothed spans
    CHECK_THROWS_WITH(b.Predict("cnn_joint", test.leftCols(50)), doctest::Contains("unknown baseline"));
  }

  TEST_CASE("report order keeps every name, the table's first and then the others, and paper order puts its rows first") {
    const std::vector<std::string> order = tt::ReportOrder({"zeta", "kalman", "mean", "cnn_joint"});
    CHECK(order == std::vector<std::string>{"mean", "kalman", "cnn_joint", "zeta"});
    const std::vector<std::string> paper =
        tt::PaperOrder({"kalman", "cnn_iterative", "cnn_joint", "mean", "decision_tree", "zeta"});
    CHECK(paper == std::vector<std::string>{"decision_tree", "mean", "cnn_joint", "cnn_iterative", "kalman", "zeta"});
  }

  TEST_CASE("the printed tables and the run's figures show every method of the report") {
    const std::vector<std::string> names = EveryName();
    const json report = ReportOf(names);
    std::ostringstream out;
    tt::PrintTables(report, out);
    const std::string text = out.str();
    const size_t table2 = text.find("Table 2");
    REQUIRE(table2 != std::string::npos);
    const std::string t1 = text.substr(0, table2), t2 = text.substr(table2);
    const std::vector<std::string> horizon = Labels(tt::internal::ErrorVsHorizonChart(report));
    std::map<std::string, tt::Matrix> forecasts;
    for (const auto& n : names) forecasts[n] = tt::Matrix::Constant(1, 50, 3.0f);
    tt::Window w;
    w.xy.assign(100, 1.0f);
    const std::vector<trajcast::plot::Chart> fig3 = tt::internal::TrajectoryPanels(w, "test", 25, forecasts);
    REQUIRE(fig3.size() == 2);
    for (const auto& n : names) {
      CAPTURE(n);
      CHECK(t1.find("\n" + n + " ") != std::string::npos);
      const tt::Method* m = tt::FindMethod(n);
      const std::string label = m == nullptr ? "+ " + n : m->paper_mse ? m->label : std::string("+ ") + m->label;
      CHECK(t2.find("\n" + label + " ") != std::string::npos);
      CHECK(std::count(horizon.begin(), horizon.end(), n) == 1);
      for (const auto& panel : fig3) {
        const std::vector<std::string> l = Labels(panel);
        CHECK(std::count(l.begin(), l.end(), n) == 1);
      }
    }
  }
}
