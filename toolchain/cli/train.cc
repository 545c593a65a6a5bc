// trajcast train --tracks tracks.csv --out DIR [--strategy joint|independent|iterative|all] ...
//
// Defaults (chosen so a KITTI run takes minutes on 2 cores, see docs): the paper's network
// (kernel 3, filters 24..1024, dense 256/128/64, linear), alpha 25, beta 50, stride 50, batch 3,
// lr 1e-4, split by sequence, positions relative to the last one and standardised, at most
// --epochs 30 with early stopping (--patience 8) on the validation MSE.
// --config paper: raw pixels, random 80/20 split, batch 3, lr 1e-4 (the flags it fixes may not be
// given with it).
#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "toolchain/cli/commands.h"
#include "toolchain/train/run.h"

namespace trajcast::cli {
namespace {

struct TrainOptions {
  train::TrainSettings s;
  std::string strategy = "all", split = "sequence", normalize = "relative", activation = "linear";
  std::string config = "default";
  std::vector<uint32_t> filters{24, 32, 64, 128, 256, 512, 1024};
  std::vector<uint32_t> dense{256, 128, 64};
  uint32_t stride = 0;  // 0: beta
  bool no_plots = false, no_progress = false;
};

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

}  // namespace

void SetupTrainCommand(CLI::App& app) {
  auto o = std::make_shared<TrainOptions>();
  train::TrainSettings& ts = o->s;
  CLI::App* cmd = app.add_subcommand("train", "Cut windows, split, fit every baseline and train the CNN "
                                               "strategies; writes checkpoints, report.json and plots to DIR");
  cmd->add_option("--tracks", ts.tracks, "tracks CSV (DESIGN.md)")->required();
  cmd->add_option("--out", ts.out, "run directory")->required();
  cmd->add_option("--strategy", o->strategy, "joint, independent, iterative, all, or a comma list")->capture_default_str();
  CLI::Option* alpha = cmd->add_option("--alpha", ts.alpha, "observed steps")->capture_default_str();
  CLI::Option* beta = cmd->add_option("--beta", ts.beta, "observed + predicted steps")->capture_default_str();
  CLI::Option* stride = cmd->add_option("--stride", o->stride, "window start spacing (default: beta, non-overlapping)");
  CLI::Option* split = cmd->add_option("--split", o->split, "sequence (no sequence in two parts) or random (the paper)")
                           ->capture_default_str();
  cmd->add_option("--test-fraction", ts.split.test_fraction, "fraction of windows for the test set")->capture_default_str();
  cmd->add_option("--val-fraction", ts.split.val_fraction, "fraction of the rest for validation")->capture_default_str();
  cmd->add_option("--seed", ts.split.seed, "split, initialisation and shuffling seed")->capture_default_str();
  CLI::Option* norm = cmd->add_option("--normalize", o->normalize, "relative (to the last position, standardised) or none (raw pixels)")
                          ->capture_default_str();
  cmd->add_option("--epochs", ts.cnn.epochs, "maximum epochs per network")->capture_default_str();
  CLI::Option* batch = cmd->add_option("--batch", ts.cnn.batch, "batch size")->capture_default_str();
  CLI::Option* lr = cmd->add_option("--lr", ts.cnn.lr, "Adam learning rate")->capture_default_str();
  cmd->add_option("--patience", ts.cnn.patience, "early stopping: epochs without validation improvement")->capture_default_str();
  CLI::Option* kernel = cmd->add_option("--kernel", ts.cnn.cnn.kernel, "Conv1D kernel size")->capture_default_str();
  CLI::Option* filters = cmd->add_option("--filters", o->filters, "Conv1D filters per layer")->delimiter(',')->capture_default_str();
  CLI::Option* dense = cmd->add_option("--dense", o->dense, "hidden dense sizes")->delimiter(',')->capture_default_str();
  CLI::Option* act = cmd->add_option("--activation", o->activation, "linear (the paper) or relu")->capture_default_str();
  CLI::Option* blocks = cmd->add_option("--blocks", ts.cnn.blocks, "independent strategy: number of horizon blocks")->capture_default_str();
  cmd->add_option("--iter-offsets", ts.cnn.iterative_offsets,
                  "iterative strategy: one-step samples per window and epoch (0: all)")->capture_default_str();
  cmd->add_option("--threads", ts.cnn.threads, "training threads (0: all cores)")->capture_default_str();
  cmd->add_option("--config", o->config, "default, or paper (raw pixels, random split, batch 3, lr 1e-4)")->capture_default_str();
  cmd->add_flag("--resume", ts.resume, "continue the run in DIR from its checkpoints");
  cmd->add_flag("--overwrite", ts.overwrite, "replace a run already in DIR");
  cmd->add_flag("--no-plots", o->no_plots, "skip the PNG plots");
  cmd->add_flag("--no-progress", o->no_progress, "no progress bar on stderr");

  cmd->callback([o, alpha, beta, stride, split, norm, batch, lr, kernel, filters, dense, act, blocks] {
    train::TrainSettings& s = o->s;
    if (o->config == "paper") {
      for (CLI::Option* fixed : {alpha, beta, stride, split, norm, batch, lr, kernel, filters, dense, act, blocks}) {
        if (fixed->count() > 0) {
          throw CLI::ValidationError(fixed->get_name(), "is fixed by --config paper; drop one of them");
        }
      }
      o->split = "random";
      o->normalize = "none";
      s.cnn.batch = 3;
      s.cnn.lr = 1e-4f;
    } else if (o->config != "default") {
      throw CLI::ValidationError("--config", "unknown config '" + o->config + "' (default, paper)");
    }
    s.config = o->config;
    s.strategies = ParseStrategies(o->strategy);
    if (o->split == "sequence") {
      s.split.mode = train::SplitMode::kSequence;
    } else if (o->split == "random") {
      s.split.mode = train::SplitMode::kRandom;
    } else {
      throw CLI::ValidationError("--split", "unknown split '" + o->split + "' (sequence, random)");
    }
    if (o->normalize == "relative") {
      s.cnn.relative = true;
    } else if (o->normalize == "none") {
      s.cnn.relative = false;
    } else {
      throw CLI::ValidationError("--normalize", "unknown normalisation '" + o->normalize + "' (relative, none)");
    }
    try {
      s.cnn.cnn.activation = formats::ParseActivation(o->activation);
    } catch (const std::runtime_error& e) {
      throw CLI::ValidationError("--activation", e.what());
    }
    s.stride = o->stride == 0 ? s.beta : o->stride;
    s.cnn.cnn.filters = o->filters;
    s.cnn.cnn.dense = o->dense;
    s.cnn.seed = s.split.seed;
    s.plots = !o->no_plots;
    s.progress = !o->no_progress;
    try {
      train::ValidateSettings(s);
    } catch (const std::runtime_error& e) {
      throw CLI::ValidationError(e.what());
    }
    train::RunTrain(s, std::cout);
  });
}

}  // namespace trajcast::cli
