// trajcast inspect model.tcm
#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>
#include <stdexcept>

#include "formats/atomic_file.h"
#include "toolchain/cli/commands.h"
#include "toolchain/export/export.h"

namespace trajcast::cli {

void SetupInspectCommand(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("inspect", "Print what a model file holds and verify it with the runtime");
  cmd->add_option("model", *path, "model file (.tcm)")->required()->check(CLI::ExistingFile);
  cmd->callback([path] {
    const std::vector<uint8_t> bytes = formats::ReadFileBytes(*path);
    if (!exporter::InspectModel(bytes, std::cout)) throw std::runtime_error(*path + ": rejected by the runtime");
  });
}

}  // namespace trajcast::cli
