// `trajcast train` and `trajcast eval` as library calls: windowing, split, baselines, CNNs,
// test evaluation, report.json, tables and plots. The CLI files only parse flags.
//
// A run directory holds:
//   run.json          settings, fingerprint, split (sequences and window ids), counts
//   baselines.json    the fitted baselines (linear regression, tree, Kalman noise)
//   cnn_<s>.ckpt      one per trained strategy (best networks + resumable state), see cnn_model.h
//   report.json       test metrics of every method (format below)
//   *.png             learning curves, Fig. 3 / 4b / 5 analogues, error against horizon
//
// report.json: {"format": "trajcast-report", "version": 1, "tool_version", "created_utc",
//   "tracks": {"path", "sha256"}, "seed", "settings": {...}, "split": {"mode", "test_fraction",
//   "val_fraction", "train_sequences", "val_sequences", "test_sequences"},
//   "counts": {"tracks", "runs", "windows", "train", "val", "test", "skipped_failed_tracks"},
//   "horizon_block", "blocks": ["t25-30", ...], "best_method",
//   "methods": {name: {"mse", "ade", "fde", "per_step_rmse": [horizon], "block_mse": [blocks],
//                      "median_displacement", "p90_displacement", "windows", "seconds",
//                      ("block_mse_sum" for cnn_independent), ("training" for CNNs)}}}
#ifndef TRAJCAST_TOOLCHAIN_TRAIN_RUN_H_
#define TRAJCAST_TOOLCHAIN_TRAIN_RUN_H_

#include <nlohmann/json.hpp>

#include <cstdint>
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

#include "toolchain/train/cnn_model.h"
#include "toolchain/train/metrics.h"
#include "toolchain/train/windows.h"

namespace trajcast::train {

struct TrainSettings {
  std::string tracks, out;
  std::vector<CnnStrategy> strategies{CnnStrategy::kJoint, CnnStrategy::kIndependent, CnnStrategy::kIterative};
  uint32_t alpha = 25, beta = 50, stride = 50;
  SplitOptions split;
  CnnTrainOptions cnn;  // cnn.relative is --normalize relative; cnn.seed = split.seed
  std::string config = "default";  // or "paper"
  bool resume = false, overwrite = false, plots = true, progress = true;
};

// Throws std::runtime_error naming the flag when settings are invalid.
void ValidateSettings(const TrainSettings& s);
nlohmann::json SettingsToJson(const TrainSettings& s);

// Runs everything; tables go to `out`, the progress bar to stderr (when s.progress).
// Returns the report (also written to DIR/report.json).
nlohmann::json RunTrain(const TrainSettings& s, std::ostream& out);

// Evaluates every method saved in run_dir on the windows of `tracks` (all of them are test
// windows), writing out_dir/report.json (same format) and the error-vs-horizon plot.
nlohmann::json RunEval(const std::string& tracks, const std::string& run_dir, const std::string& out_dir,
                       std::ostream& out, bool plots = true);

// The paper's Table 1 (MSE per horizon block) and Table 2 (test MSE) layouts, with our extra rows
// and columns, from a report.
void PrintTables(const nlohmann::json& report, std::ostream& out);

// Method names in report order.
const std::vector<std::string>& MethodOrder();

nlohmann::json MetricsToJson(const Metrics& m);

std::string UtcNow();  // ISO 8601

}  // namespace trajcast::train

#endif  // TRAJCAST_TOOLCHAIN_TRAIN_RUN_H_
