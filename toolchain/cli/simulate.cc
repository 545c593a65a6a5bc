// `trajcast simulate`: the firmware simulator (firmware_sim/), same flags as `firmware_sim`.
#include <CLI/CLI.hpp>
#include <memory>

#include "firmware_sim/cli.h"
#include "toolchain/cli/commands.h"

namespace trajcast::cli {

void SetupSimulateCommand(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "simulate", "replay tracks through the runtime frame by frame under a per-frame deadline (report.json)");
  auto cl = std::make_shared<firmware_sim::CommandLine>();
  firmware_sim::AddSimulateOptions(*sub, *cl);
  sub->callback([cl] { firmware_sim::RunSimulate(*cl); });
}

}  // namespace trajcast::cli
