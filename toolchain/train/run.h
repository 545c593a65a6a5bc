// `trajcast train` and `trajcast eval` as library calls: windowing, split, baselines, CNNs,
// test evaluation, report.json, tables and plots. The CLI files only parse flags.
//
// A run directory holds:
//   run.json          settings, fingerprint, split (sequences and window ids), counts
//   baselines.json    the fitted baselines (linear regression, tree, Kalman noise)
//   cnn_<s>.ckpt      one per trained strategy (best networks + resumable state), see cnn_model.h;
//                     with --ensemble N a copy of the best-validation member, the members in
//                     cnn_<s>.member<k>.ckpt (k = 1..N)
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
//                      ("block_mse_sum" for cnn_independent), ("training" for CNNs)}},
//   "intervals" (train, eval) or "crossval" (--folds, on the pooled out-of-fold windows):
//     {"windows", "sequences", "resamples", "interval",
//      "methods": {name: {"mse"|"ade"|"fde": {"mean", "lo", "hi"},
//                         "minus_kalman": {"mse"|"ade"|"fde": {"mean", "lo", "hi"}} (paired),
//                         "ade_over_constant_velocity": {"mean", "lo", "hi"}}}},
//     each interval table also has "ranking": {"rankable", "rule", "reason"} (below),
//   "ranking": the test set's: rankable only with >= 30 windows from >= 3 sequences; otherwise
//     every printed table and the "best by MSE" line say so (reason),
//   "folds" (--folds): per fold its sequences, counts, every method's test metrics and its fitted
//     baselines (ridge_selection: how the ridge penalty was chosen)}
// --folds additionally: "crossval" is repeat 1's table ("methods_from_repeat": 1) with
//   "repeats": [every repeat's table] (R > 1), "ridge_lambda": {"values", "fits", "at_grid_edge",
//   "grid_extended", "methods"}, and "summary_over_repeats": {"repeats", "paper_repeats",
//   "methods": {name: {"repeats", "in_repeats", "ade_mean", "ade_sd", "ratio_to_cv",
//   "ratio_to_cv_mean", "ratio_to_cv_sd", "median_window_ade_ratio",
//   "median_window_ade_ratio_per_repeat", "paired_vs_kalman", "paired_vs_linear_regression",
//   "paired_vs_ridge_cv_residual": [{"mean", "lo", "hi"} per repeat, px]}}};
//   "per_sequence": {"sequences", "windows", "methods": {name: {"ade": [per sequence], "repeats"}}},
//   "per_horizon": {"steps", "methods": {name: {"ade": [per step], "repeats"}}} (means over the
//   repeats that have the method), "repeats" (R > 1): [{"repeat", "fold_seed", "cnn_seed",
//   "paper_row", "folds"}]; the top-level "methods" and "folds" are repeat 1's.
//
// Protocol: test windows are cut at stride beta from the test sequences whatever --stride is,
// and the split is made on those windows, so no sequence changes part with --stride; --stride
// applies to the training and validation sequences only. --split random with --stride < beta is
// refused (overlapping windows would straddle the parts). Methods: every baseline, cnn_<strategy>,
// and cnn_joint_paper (the paper's network, raw pixels, batch 3, lr 1e-4, on stride-beta windows
// of the same training sequences) unless --no-paper-row or --config paper.
#ifndef TRAJCAST_TOOLCHAIN_TRAIN_RUN_H_
#define TRAJCAST_TOOLCHAIN_TRAIN_RUN_H_

#include <nlohmann/json.hpp>

#include <cstdint>
#include <iosfwd>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "host/clock.h"
#include "toolchain/train/cnn_model.h"
#include "toolchain/train/metrics.h"
#include "toolchain/train/windows.h"

namespace trajcast::train {

constexpr uint32_t kDefaultTrainStride = 5;

// Defaults chosen by 5-fold cross-validation on the KITTI tracks (README, toolchain/train).
inline CnnTrainOptions DefaultCnnOptions() {
  CnnTrainOptions o;
  // Small enough that the 5-member ensemble fits a 2 MB-flash Cortex-M7 (about 160 k float32
  // parameters in all); 32,64,64 + dense 64 was no better (issue #21, toolchain/train/README.md).
  o.cnn.filters = {16, 32, 32};
  o.cnn.dense = {32};
  o.cnn.pool = nn::Pool::kFlatten;  // issue #21: the position in time of a conv feature matters
  o.cnn.activation = nn::Activation::kRelu;
  o.batch = 16;
  o.lr = 1e-3f;
  o.epochs = 30;
  o.patience = 6;
  o.residual.constant_velocity = true;
  o.residual.velocity_span = 1;
  o.loss = CnnLoss::kAde;        // issue #21: trained on the metric it is judged on
  o.select = CnnSelect::kAde;
  o.head_init = HeadInit::kAuto;  // zero under the residual: the untrained network is constant velocity
  o.weight_decay = 1e-3f;
  o.flip = true;
  return o;
}

// --inputs: what the CNN sees per past step. kAuto: (x, y, w, h) when the tracks carry box sizes
// (some w or h > 0), else (x, y); the iterative strategy always takes (x, y) (its rollout cannot
// produce boxes). kXywh on tracks without box sizes, or with the iterative strategy, is refused.
enum class InputsMode { kAuto, kXy, kXywh };
inline constexpr std::pair<const char*, InputsMode> kInputsModeNames[] = {
    {"xy", InputsMode::kXy}, {"xywh", InputsMode::kXywh}, {"auto", InputsMode::kAuto}};

// The names of the CNN options that are switches (--normalize, --residual, --loss, --select,
// --pool), by their value in CnnTrainOptions (relative, residual.constant_velocity, loss, select,
// cnn.pool, head_init). run.json records them by these names, except --loss per-axis as
// "per_axis" (its name in run.json before --loss ade; LossJsonName) and --head-init as what auto
// resolved to ("zero" or "uniform").
inline constexpr std::pair<const char*, bool> kNormalizeNames[] = {{"relative", true}, {"none", false}};
inline constexpr std::pair<const char*, bool> kResidualNames[] = {{"cv", true}, {"none", false}};
inline constexpr std::pair<const char*, CnnLoss> kLossNames[] = {
    {"ade", CnnLoss::kAde}, {"isotropic", CnnLoss::kIsotropic}, {"per-axis", CnnLoss::kPerAxis}};
inline constexpr std::pair<const char*, CnnSelect> kSelectNames[] = {{"ade", CnnSelect::kAde}, {"mse", CnnSelect::kMse}};
inline constexpr std::pair<const char*, nn::Pool> kPoolNames[] = {{"max", nn::Pool::kMax}, {"flatten", nn::Pool::kFlatten}};
inline constexpr std::pair<const char*, HeadInit> kHeadInitNames[] = {
    {"auto", HeadInit::kAuto}, {"zero", HeadInit::kZero}, {"uniform", HeadInit::kUniform}};
const char* LossJsonName(CnnLoss loss);  // "ade", "isotropic", "per_axis"

struct TrainSettings {
  std::string tracks, out;
  std::vector<CnnStrategy> strategies{CnnStrategy::kJoint};
  uint32_t alpha = 25, beta = 50, stride = kDefaultTrainStride;
  SplitOptions split;
  CnnTrainOptions cnn = DefaultCnnOptions();  // cnn.relative is --normalize relative; cnn.seed = split.seed
  std::string config = "default";  // or "paper"
  bool resume = false, overwrite = false, plots = true, progress = true;
  uint32_t folds = 0;      // >= 2: K-fold cross-validation by sequence (RunCrossVal)
  // --repeats R (with --folds): the K-fold cross-validation R times, repeat r (0-based) with the
  // fold assignment and validation draws of seed + r and the CNNs initialised and shuffled with
  // seed + r * ensemble (so training variance is inside the spread over repeats, and no ensemble
  // member of one repeat is a member of another); DIR/repeat<r+1>/fold<k>/
  // when R > 1, DIR/fold<k>/ when R = 1. report.json crossval.summary_over_repeats.
  uint32_t repeats = 1;
  bool paper_row = true;   // also train cnn_joint_paper beside the chosen configuration
  // --paper-repeats N: the paper's row in the first N repeats only, 0 = every repeat (the
  // default: 6-8 s per fold on the AMD EPYC); the tables and report.json say how many repeats
  // each row has. PaperRepeats(s) resolves it.
  uint32_t paper_repeats = 0;
  // Epoch cap of the paper's row (cnn_joint_paper) beside the chosen configuration; --config
  // paper itself trains --epochs. The row's 2.4 M-parameter network at batch 3 is most of a run's
  // time (README, toolchain/train): at 30 epochs --folds 5 took about 40 min on 2 cores.
  uint32_t paper_epochs = 10;
  // Seeds per CNN strategy (--ensemble N, default 5): members trained with seeds seed, seed+1,
  // ...; the method cnn_<s> is the mean of the members' forecasts (what `export` writes: one model
  // file with the N members, which the runtime averages), cnn_<s>_best_member the member with the
  // lowest validation ADE (MSE with --select mse), of which cnn_<s>.ckpt is a copy (`export
  // --member-best` writes it alone); the members in cnn_<s>.member<k>.ckpt, k = 1..N. 1: one
  // network, cnn_<s>.ckpt only.
  uint32_t ensemble = 5;
  uint32_t bootstrap = 2000;  // resamples for the intervals
  InputsMode inputs = InputsMode::kXy;  // resolved into cnn.box_inputs by ResolveInputs
};

// Repeats with the paper's row: --paper-repeats, 0 = all of --repeats; 0 without the row.
inline uint32_t PaperRepeats(const TrainSettings& s) {
  if (!s.paper_row || s.config == "paper") return 0;
  return s.paper_repeats == 0 ? s.repeats : s.paper_repeats;
}

// The defaults (TrainSettings{}) and the paper's configuration (--config paper: the paper's
// network, raw pixels, random split, stride beta, batch 3, lr 1e-4, none of the options below).
TrainSettings PaperSettings(TrainSettings s);
// The paper's CNN training options with epochs, patience, threads, seed, report_block of `base`.
CnnTrainOptions PaperCnnOptions(const CnnTrainOptions& base);

// s with cnn.box_inputs set from s.inputs and the windows (throws when --inputs xywh meets tracks
// without box sizes); `out` gets one line saying what was chosen under kAuto.
TrainSettings ResolveInputs(const TrainSettings& s, const std::vector<Window>& windows, std::ostream& out);
const char* InputsName(InputsMode m);  // its name in kInputsModeNames

// Throws std::runtime_error naming the flag when settings are invalid.
void ValidateSettings(const TrainSettings& s);
nlohmann::json SettingsToJson(const TrainSettings& s);

// Runs everything; tables go to `out`, the progress bar to stderr (when s.progress).
// Returns the report (also written to DIR/report.json).
// With s.folds >= 2 it is RunCrossVal.
nlohmann::json RunTrain(const TrainSettings& s, std::ostream& out);
// K-fold cross-validation by sequence: per fold, everything RunTrain fits, on that fold's
// sequences as test (validation from the others); DIR/fold<k>/ holds each fold's checkpoints
// (DIR/repeat<r>/fold<k>/ with --repeats R > 1), and report.json the pooled out-of-fold metrics
// with intervals, per repeat and summarised over repeats.
nlohmann::json RunCrossVal(const TrainSettings& s, std::ostream& out);

// Evaluates every method saved in run_dir on the windows of `tracks` (all of them are test
// windows), writing out_dir/report.json (same format) and the error-vs-horizon plot.
// A --folds run (run.json "folds", models in run_dir/fold<k>/; or "repeats", models in
// run_dir/repeat<r>/fold<k>/, all R x K of them): every fold's models forecast
// every window; a method's per-window error is the mean over the K fold models (its metrics are
// the mean of the folds' own, listed under "folds"), and the interval table ("intervals",
// "models_per_window": K) resamples sequences with each window's K forecasts together.
nlohmann::json RunEval(const std::string& tracks, const std::string& run_dir, const std::string& out_dir,
                       std::ostream& out, bool plots = true);

// The paper's Table 1 (MSE per horizon block) and Table 2 (test MSE) layouts, with our extra rows
// and columns, from a report.
void PrintTables(const nlohmann::json& report, std::ostream& out);

nlohmann::json MetricsToJson(const Metrics& m);

using host::UtcNow;  // ISO 8601 (host/clock.h)

}  // namespace trajcast::train

#endif  // TRAJCAST_TOOLCHAIN_TRAIN_RUN_H_
