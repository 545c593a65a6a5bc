// Pieces of `train` / `eval` shared by run.cc, fit.cc, eval.cc, crossval.cc, settings.cc,
// tables.cc and plots.cc (internal to trajcast_train; the API is run.h).
#ifndef TRAJCAST_TOOLCHAIN_TRAIN_RUN_INTERNAL_H_
#define TRAJCAST_TOOLCHAIN_TRAIN_RUN_INTERNAL_H_

#include <nlohmann/json.hpp>

#include <cstdint>
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

#include "host/plot/plot.h"
#include "toolchain/train/baselines.h"
#include "toolchain/train/cnn_model.h"
#include "toolchain/train/metrics.h"
#include "toolchain/train/run.h"
#include "toolchain/train/windows.h"

namespace trajcast::train::internal {

using Json = nlohmann::json;

// ---- run.cc
double Now();                        // steady clock, seconds
std::string FormatDuration(double s);  // "1h02m", "3m05s", "42s"
std::string ReadText(const std::string& path);
Json ReadJson(const std::string& path);  // throws naming the path when it is not JSON

// The fixed protocol: test windows at stride beta (the split is made on them, so sequences stay
// in their part whatever --stride is); training and validation windows at --stride from the
// training and validation sequences only.
struct Protocol {
  std::string sha;                    // of the tracks file
  WindowCounts counts;                // of the stride-beta windows
  std::vector<Window> test_windows;   // stride beta
  std::vector<Window> train_windows;  // stride --stride (a copy of test_windows when it is beta)
};
Protocol CutProtocol(const TrainSettings& s);

struct PartData {
  TrainData data;                     // train and val at --stride
  TrainData paper;                    // train and val at stride beta (the paper's row)
  Matrix test_past, test_future;
  Matrix test_box;  // [n][2*alpha] (w, h) of the test windows' past steps
  std::vector<size_t> train_idx, val_idx;  // into train_windows (test_windows under --split random)
  std::vector<size_t> test_idx;            // into test_windows
  std::vector<std::string> train_groups;   // the sequence of every training window (the ridge's grouped CV)
};
PartData MakePartData(const TrainSettings& s, const Protocol& p, const Split& split);

// The fields every report.json starts with (run.h), "methods" empty.
Json ReportHead(const Json& tracks, const Json& seed, const Json& settings, const Json& split, const Json& counts,
                uint32_t alpha, uint32_t beta, uint32_t block);
// The report's "plots" (the files `written`), DIR/report.json, and Tables 1 and 2 on `out`.
void SaveReport(const std::string& dir, const std::vector<std::string>& written, Json* report, std::ostream& out);

struct Evaluated;
struct FoldOutcome;
// ---- fit.cc
// Fits every baseline, trains every CNN (and the paper's row when s.paper_row), scores all on
// the test windows; checkpoints and baselines.json go to dir.
FoldOutcome FitAndScore(const TrainSettings& s, const PartData& d, const std::string& dir, const Json& run_info,
                        std::ostream& out);

// ---- crossval.cc
// Per method: mean and cluster-bootstrap interval of MSE, ADE, FDE; the paired difference to the
// Kalman filter; ADE over constant velocity's (format in run.h).
Json IntervalTable(const std::map<std::string, Matrix>& pred, const Matrix& truth,
                   const std::vector<std::string>& cluster, uint32_t resamples, uint64_t seed);
// Prints the table; with "summary_over_repeats" in it, a column of ADE / CV mean ± sd over repeats.
void PrintIntervalTable(const Json& table, std::ostream& out, const std::string& title);

// ---- crossval_summary.cc: --folds K --repeats R
// One repeat's pooled out-of-fold forecasts (rows in the protocol's test-window order, the same in
// every repeat) and its interval table.
struct CrossValRepeat {
  const std::map<std::string, Matrix>* preds;
  const Json* table;
};
// crossval.summary_over_repeats (format in run.h): per method over the repeats that have it, the
// pooled ADE ratio to constant velocity (mean, sd), the median per-window ADE ratio, and the
// paired ADE differences to kalman, linear_regression and ridge_cv_residual per repeat (cluster
// bootstrap over sequences, the same resamples in every repeat).
Json SummaryOverRepeats(const std::vector<CrossValRepeat>& reps, const Matrix& truth,
                        const std::vector<std::string>& cluster, const TrainSettings& s);
// report.json per_sequence: ADE per method per sequence (mean over the repeats that have it).
Json PerSequenceTable(const std::vector<CrossValRepeat>& reps, const Matrix& truth, const std::vector<std::string>& cluster);
// report.json per_horizon: ADE (mean displacement, px) at every future step per method.
Json PerHorizonCurves(const std::vector<CrossValRepeat>& reps, const Matrix& truth);
// The summary and the paired differences of every cnn_* row per repeat, and the per-sequence ADE.
void PrintRepeatSummary(const Json& summary, const Json& per_sequence, std::ostream& out);

// ---- tables.cc: when a test set is too small to rank methods
// Fewer than kRankMinSequences sequences or fewer than kRankMinWindows windows: the table's
// means are reported, but no "best" is claimed (report.json "ranking", every printed table).
constexpr size_t kRankMinWindows = 30, kRankMinSequences = 3;
// {"rankable", "rule", "reason"} for a test set of `windows` from `sequences`.
Json RankingJson(size_t windows, size_t sequences);
// table["ranking"] from its windows and sequences.
void SetTableRanking(Json* table);
// report["ranking"] = table["ranking"].
void SetRanking(Json* report, const Json& table);

// ---- settings.cc
// What must not change for --resume: everything but epochs, patience, threads, strategies.
Json Fingerprint(const Json& settings, const std::string& sha);

// ---- tables.cc
std::string BlockLabel(uint32_t alpha, uint32_t first, uint32_t last);  // "t25-30"
std::vector<std::string> BlockLabels(uint32_t alpha, uint32_t horizon, uint32_t block);

struct Evaluated {  // one method on the test windows
  Matrix pred;
  Metrics metrics;
  double seconds = 0;
};
Json MethodJson(const Evaluated& e);
// best_method, and the independent CNN's block_mse_sum.
void FinishReport(Json* report, const std::map<std::string, Evaluated>& results);
// The keys of report["methods"] (or of an interval table's "methods").
std::vector<std::string> MethodNames(const Json& report);

struct FoldOutcome {
  std::map<std::string, Evaluated> results;  // every method on the test windows
  Baselines baselines;
  std::map<std::string, Json> headers;   // strategy name -> checkpoint header (plots)
  std::map<std::string, Json> training;  // method -> training summary (report.json)
};

// ---- plots.cc (each appends the paths it wrote to *written)
// learning_<strategy>.png, and fig4b_joint_blocks.png or fig5_independent.png, from a checkpoint header.
void PlotLearning(const std::string& dir, const std::string& strategy, const Json& header,
                  std::vector<std::string>* written);
// learning_curves.png: validation MSE in pixels of every strategy (Fig. 4a analogue).
void PlotStrategies(const std::string& dir, const std::map<std::string, Json>& headers,
                    std::vector<std::string>* written);
// error_vs_horizon.png from a report: every method's per-step RMSE.
void PlotErrorVsHorizon(const std::string& dir, const Json& report, std::vector<std::string>* written);
// ade_vs_horizon.png: per_horizon's ADE per step of every method (--folds).
void PlotPerHorizon(const std::string& dir, const Json& per_horizon, std::vector<std::string>* written);
// ade_per_sequence.png: per_sequence's ADE of every sequence (x: the sequences, largest first).
void PlotPerSequence(const std::string& dir, const Json& per_sequence, std::vector<std::string>* written);
plot::Chart ErrorVsHorizonChart(const Json& report);
// fig3_trajectory.png: one test window, past / truth / every forecast (rows of 2*horizon); the
// panels are x and y.
void PlotTrajectory(const std::string& dir, const Window& w, const std::string& title_suffix, uint32_t alpha,
                    const std::map<std::string, Matrix>& forecasts, std::vector<std::string>* written);
std::vector<plot::Chart> TrajectoryPanels(const Window& w, const std::string& title_suffix, uint32_t alpha,
                                          const std::map<std::string, Matrix>& forecasts);

}  // namespace trajcast::train::internal

#endif  // TRAJCAST_TOOLCHAIN_TRAIN_RUN_INTERNAL_H_
