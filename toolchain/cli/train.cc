// trajcast train --tracks tracks.csv --out DIR [--strategy joint|independent|iterative|all] ...
//
// Defaults (train/run.h DefaultCnnOptions, chosen by 5-fold cross-validation on KITTI): joint
// strategy, a small ReLU CNN (filters 16,32,32, flatten, dense 32; an ensemble of 5) forecasting the residual on constant
// velocity, trained on the ADE in pixels and early-stopped on validation ADE, AdamW (lr 1e-3, weight decay 1e-3, batch 16), left-right flip
// augmentation, training windows at stride 5, test windows at stride beta, split by sequence;
// --folds K cross-validates.
// --config paper: the paper's network, raw pixels, random 80/20 split, stride beta, batch 3,
// lr 1e-4 (the flags it fixes may not be given with it).
#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "toolchain/cli/choice_option.h"
#include "toolchain/cli/commands.h"
#include "toolchain/train/run.h"

namespace trajcast::cli {
namespace {

std::vector<std::string> FilterNames(const std::vector<uint32_t>& filters) {
  std::vector<std::string> out;
  for (uint32_t f : filters) out.push_back(std::to_string(f));
  return out;
}

struct TrainOptions {
  train::TrainSettings s;
  std::string strategy = "joint", activation = "relu", config = "default";
  std::vector<std::string> filters = FilterNames(train::DefaultCnnOptions().cnn.filters);
  std::vector<uint32_t> dense = train::DefaultCnnOptions().cnn.dense;
  uint32_t stride = 0;  // 0: the default (train::kDefaultTrainStride; beta under --config paper)
  bool no_plots = false, no_progress = false, no_paper_row = false;
  std::vector<CLI::Option*> fixed_by_paper;  // the flags --config paper sets itself
};

// --filters: a comma list of conv widths, or "none" (no conv layer: with --pool flatten an MLP on
// the window).
std::vector<uint32_t> ParseFilters(const std::vector<std::string>& items) {
  if (items.size() == 1 && items[0] == "none") return {};
  std::vector<uint32_t> out;
  for (const std::string& item : items) {
    size_t used = 0;
    unsigned long v = 0;
    try {
      v = std::stoul(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || item.empty() || item[0] == '-' || v > 0xFFFFFFFFul) {
      throw CLI::ValidationError("--filters", "'" + item + "' is not a filter count (a comma list of integers, or none)");
    }
    out.push_back(static_cast<uint32_t>(v));
  }
  return out;
}

std::vector<train::CnnStrategy> ParseStrategies(const std::string& text) {
  if (text == "all") {
    return {train::CnnStrategy::kJoint, train::CnnStrategy::kIndependent, train::CnnStrategy::kIterative};
  }
  std::vector<train::CnnStrategy> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    try {
      out.push_back(train::ParseStrategy(item));
    } catch (const std::runtime_error&) {
      throw CLI::ValidationError("--strategy", "unknown strategy '" + item + "' (joint, independent, iterative, all)");
    }
  }
  return out;
}

// The data, the windows and the split (the help lists the flags in the order they are added).
void AddDataFlags(CLI::App* cmd, TrainOptions* o) {
  train::TrainSettings& ts = o->s;
  cmd->add_option("--tracks", ts.tracks, "tracks CSV (DESIGN.md)")->required();
  cmd->add_option("--out", ts.out, "run directory")->required();
  cmd->add_option("--strategy", o->strategy, "joint, independent, iterative, all, or a comma list")->capture_default_str();
  o->fixed_by_paper.push_back(cmd->add_option("--alpha", ts.alpha, "observed steps")->capture_default_str());
  o->fixed_by_paper.push_back(cmd->add_option("--beta", ts.beta, "observed + predicted steps")->capture_default_str());
  o->fixed_by_paper.push_back(
      cmd->add_option("--stride", o->stride, "training window spacing (default 5; test windows are always at stride beta)"));
  o->fixed_by_paper.push_back(AddChoiceOption(cmd, "--split", &ts.split.mode, train::kSplitModeNames, "split",
                                              "sequence (no sequence in two parts) or random (the paper)"));
  cmd->add_option("--test-fraction", ts.split.test_fraction, "fraction of windows for the test set")->capture_default_str();
  cmd->add_option("--val-fraction", ts.split.val_fraction, "fraction of the rest for validation")->capture_default_str();
  cmd->add_option("--seed", ts.split.seed, "split, initialisation and shuffling seed")->capture_default_str();
}

// The network and its training.
void AddNetworkFlags(CLI::App* cmd, TrainOptions* o) {
  train::TrainSettings& ts = o->s;
  std::vector<CLI::Option*>& fixed = o->fixed_by_paper;
  fixed.push_back(AddChoiceOption(cmd, "--normalize", &ts.cnn.relative, train::kNormalizeNames, "normalisation",
                                  "relative (to the last position, standardised) or none (raw pixels)"));
  cmd->add_option("--epochs", ts.cnn.epochs, "maximum epochs per network")->capture_default_str();
  fixed.push_back(cmd->add_option("--batch", ts.cnn.batch, "batch size")->capture_default_str());
  fixed.push_back(cmd->add_option("--lr", ts.cnn.lr, "Adam learning rate")->capture_default_str());
  cmd->add_option("--patience", ts.cnn.patience, "early stopping: epochs without validation improvement")->capture_default_str();
  fixed.push_back(AddChoiceOption(cmd, "--select", &ts.cnn.select, train::kSelectNames, "selection metric",
                                  "validation metric of early stopping, the kept epoch and the --ensemble best "
                                  "member: ade (px) or mse (px^2)"));
  fixed.push_back(cmd->add_option("--kernel", ts.cnn.cnn.kernel, "Conv1D kernel size")->capture_default_str());
  fixed.push_back(cmd->add_option("--filters", o->filters,
                                  "Conv1D filters per layer, or none (no conv layer; needs --pool flatten)")
                      ->delimiter(',')
                      ->capture_default_str());
  fixed.push_back(AddChoiceOption(cmd, "--pool", &ts.cnn.cnn.pool, train::kPoolNames, "pool",
                                  "max (global max pool over time) or flatten (the last conv layer's [time][channel] "
                                  "as one vector)"));
  fixed.push_back(cmd->add_option("--dense", o->dense, "hidden dense sizes")->delimiter(',')->capture_default_str());
  fixed.push_back(cmd->add_option("--activation", o->activation, "linear (the paper) or relu")->capture_default_str());
  fixed.push_back(
      cmd->add_option("--blocks", ts.cnn.blocks, "independent strategy: number of horizon blocks")->capture_default_str());
  cmd->add_option("--iter-offsets", ts.cnn.iterative_offsets,
                  "iterative strategy: one-step samples per window and epoch (0: all)")->capture_default_str();
  cmd->add_option("--threads", ts.cnn.threads, "training threads (0: all cores)")->capture_default_str();
  cmd->add_option("--folds", ts.folds, "K-fold cross-validation by sequence (0: one split)")->capture_default_str();
  cmd->add_option("--repeats", ts.repeats,
                  "with --folds: repeat the K-fold cross-validation R times, folds redrawn and CNN seeds seed + r "
                  "per repeat (mean ± sd over repeats in report.json crossval.summary_over_repeats)")
      ->capture_default_str();
  cmd->add_option("--bootstrap", ts.bootstrap, "bootstrap resamples for the 95 % intervals")->capture_default_str();
}

// The paper's row, the better forecaster's options, the configuration and the run directory.
void AddRunFlags(CLI::App* cmd, TrainOptions* o) {
  train::TrainSettings& ts = o->s;
  std::vector<CLI::Option*>& fixed = o->fixed_by_paper;
  cmd->add_flag("--no-paper-row", o->no_paper_row, "do not train the paper's configuration beside the chosen one");
  cmd->add_option("--paper-repeats", ts.paper_repeats,
                  "with --repeats: train the paper's row in the first N repeats only (0: every repeat)")
      ->capture_default_str();
  cmd->add_option("--paper-epochs", ts.paper_epochs, "epoch cap of the paper's row beside the chosen configuration")
      ->capture_default_str();
  fixed.push_back(cmd->add_option("--ensemble", ts.ensemble,
                                  "seeds per CNN strategy; cnn_<s> averages their forecasts and export writes all of "
                                  "them (the runtime averages them); cnn_<s>_best_member is the best-validation one")
                      ->capture_default_str());
  fixed.push_back(AddChoiceOption(cmd, "--residual", &ts.cnn.residual.constant_velocity, train::kResidualNames,
                                  "residual base", "cv (forecast the residual on constant velocity) or none"));
  fixed.push_back(cmd->add_option("--velocity-span", ts.cnn.residual.velocity_span,
                                  "steps over which the residual base's velocity is taken")->capture_default_str());
  fixed.push_back(AddChoiceOption(cmd, "--loss", &ts.cnn.loss, train::kLossNames, "loss",
                                  "ade (mean step displacement in px, isotropic normalisation), isotropic (MSE, "
                                  "one scale for x and y) or per-axis (MSE, x and y standardised apart)"));
  fixed.push_back(AddChoiceOption(cmd, "--head-init", &ts.cnn.head_init, train::kHeadInitNames, "head init",
                                  "auto (zero with --residual cv, else uniform), zero (the untrained network "
                                  "forecasts its residual base exactly) or uniform (PyTorch's default)"));
  fixed.push_back(
      cmd->add_option("--weight-decay", ts.cnn.weight_decay, "AdamW decoupled weight decay")->capture_default_str());
  fixed.push_back(cmd->add_flag("--flip,!--no-flip", ts.cnn.flip, "add left-right mirrored training windows (default on)"));
  fixed.push_back(AddChoiceOption(cmd, "--inputs", &ts.inputs, train::kInputsModeNames, "inputs",
                                  "xy (positions), xywh (positions and box width, height) or auto (xywh when "
                                  "the tracks carry box sizes; iterative always xy)"));
  cmd->add_option("--config", o->config, "default, or paper (raw pixels, random split, batch 3, lr 1e-4)")->capture_default_str();
  cmd->add_flag("--resume", ts.resume, "continue the run in DIR from its checkpoints");
  cmd->add_flag("--overwrite", ts.overwrite, "replace a run already in DIR");
  cmd->add_flag("--no-plots", o->no_plots, "skip the PNG plots");
  cmd->add_flag("--no-progress", o->no_progress, "no progress bar on stderr");
}

// The settings from the parsed flags; throws CLI::ValidationError naming the flag.
train::TrainSettings Settings(const TrainOptions& o) {
  train::TrainSettings s = o.s;
  if (o.config == "paper") {
    for (CLI::Option* fixed : o.fixed_by_paper) {
      if (fixed->count() > 0) throw CLI::ValidationError(fixed->get_name(), "is fixed by --config paper; drop one of them");
    }
  } else if (o.config != "default") {
    throw CLI::ValidationError("--config", "unknown config '" + o.config + "' (default, paper)");
  }
  s.config = o.config;
  s.strategies = ParseStrategies(o.strategy);
  try {
    s.cnn.cnn.activation = formats::ParseActivation(o.activation);
  } catch (const std::runtime_error& e) {
    throw CLI::ValidationError("--activation", e.what());
  }
  if (o.stride != 0) s.stride = o.stride;
  s.cnn.cnn.filters = ParseFilters(o.filters);
  s.cnn.cnn.dense = o.dense;
  s.cnn.seed = s.split.seed;
  s.paper_row = !o.no_paper_row;
  if (o.config == "paper") s = train::PaperSettings(s);
  s.plots = !o.no_plots;
  s.progress = !o.no_progress;
  try {
    train::ValidateSettings(s);
  } catch (const std::runtime_error& e) {
    throw CLI::ValidationError(e.what());
  }
  return s;
}

}  // namespace

void SetupTrainCommand(CLI::App& app) {
  auto o = std::make_shared<TrainOptions>();
  CLI::App* cmd = app.add_subcommand("train", "Cut windows, split, fit every baseline and train the CNN "
                                               "strategies; writes checkpoints, report.json and plots to DIR");
  AddDataFlags(cmd, o.get());
  AddNetworkFlags(cmd, o.get());
  AddRunFlags(cmd, o.get());
  cmd->callback([o] { train::RunTrain(Settings(*o), std::cout); });
}

}  // namespace trajcast::cli
