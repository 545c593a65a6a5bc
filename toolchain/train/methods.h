// The forecasting methods of a run, in one table: each one's name (its report.json key; a CNN's
// checkpoint is <name>.ckpt), what kind it is, how it is fitted and run, and what the paper
// printed for it. The fit and predict loops, the fit timings, the printed tables, the plots and
// the report all read this table, so a method added here appears in every one of them.
// Eigen-free: the report includes it.
#ifndef TRAJCAST_TOOLCHAIN_TRAIN_METHODS_H_
#define TRAJCAST_TOOLCHAIN_TRAIN_METHODS_H_

#include <string>
#include <vector>

#include "trajcast/forecaster.h"

namespace trajcast::train {

struct BaselineOps;  // baselines.h: how one baseline is fitted and run

enum class MethodKind { kBaseline, kCnn };

struct Method {
  const char* name;
  MethodKind kind;
  const char* label;      // the row label of Table 2
  const char* paper_mse;  // the paper's Table 2 MSE (px^2) as printed; nullptr: it printed none
  // Its place in the paper (1-based): the rows of its Table 2, then the iterative CNN it describes
  // without a number; 0: not in the paper.
  int paper_row;
  // Why the paper has no number for it, as the report says it (nullptr: "not in the paper").
  const char* paper_note = nullptr;
  const BaselineOps* baseline = nullptr;  // kBaseline: its fit and forecast
  Strategy strategy = Strategy::kJoint;   // kCnn: the strategy it trains
  bool paper_config = false;              // kCnn: trained in the paper's configuration
};

// Every method, in report order: the baselines, then the CNNs.
const std::vector<Method>& Methods();
// The table's entry for `name`; nullptr for a name not in it (e.g. an ensemble's
// cnn_<s>_best_member, which is a CNN method too but exists only in runs with --ensemble).
const Method* FindMethod(const std::string& name);
// The CNN method trained with `s` in the chosen configuration ("cnn_joint", ...).
const Method& CnnMethod(Strategy s);
// The CNN trained in the paper's configuration beside the chosen one (cnn_joint_paper).
const Method& PaperCnnMethod();
// With --ensemble, the method of a CNN method's best-validation member ("cnn_joint_best_member").
std::string BestMemberMethod(const std::string& cnn_method);

// `names` (a run's methods) in report order: the table's methods in table order, then the others
// in the order given. Nothing is dropped.
std::vector<std::string> ReportOrder(const std::vector<std::string>& names);
// `names` in the paper's order: its methods first (paper_row), then the rest in report order.
std::vector<std::string> PaperOrder(const std::vector<std::string>& names);

}  // namespace trajcast::train

#endif  // TRAJCAST_TOOLCHAIN_TRAIN_METHODS_H_
