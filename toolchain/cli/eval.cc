// trajcast eval --tracks other.csv --run DIR --out OUT
// DIR from `train` or `train --folds K` (then every fold's models score every window; a window's
// error is the mean over the K models; train/run.h RunEval).
#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>

#include "toolchain/cli/commands.h"
#include "toolchain/train/run.h"

namespace trajcast::cli {
namespace {

struct EvalOptions {
  std::string tracks, run, out;
  bool no_plots = false;
};

}  // namespace

void SetupEvalCommand(CLI::App& app) {
  auto opt = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand("eval", "Evaluate every method saved in a training run on other tracks "
                                              "(same windowing); writes OUT/report.json");
  cmd->add_option("--tracks", opt->tracks, "tracks CSV to evaluate on")->required()->check(CLI::ExistingFile);
  cmd->add_option("--run", opt->run, "directory written by `trajcast train` (with --folds: every fold's models, errors averaged over the folds)")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--out", opt->out, "output directory")->required();
  cmd->add_flag("--no-plots", opt->no_plots, "skip the PNG plot");
  cmd->callback([opt] { train::RunEval(opt->tracks, opt->run, opt->out, std::cout, !opt->no_plots); });
}

}  // namespace trajcast::cli
