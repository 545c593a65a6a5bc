// trajcast inspect model.tcm
#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>
#include <sstream>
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
    bool ok = false;
    std::ostringstream text;
    try {
      ok = exporter::InspectModel(bytes, text);
    } catch (const std::exception& e) {
      std::cout << text.str();
      throw std::runtime_error(*path + ": " + e.what());
    }
    std::cout << text.str();
    if (!ok) {
      // The error line repeats the runtime's reason from the verify line.
      const std::string marker = "REJECTED by the runtime: ";
      const std::string all = text.str();
      const size_t at = all.find(marker);
      const std::string why = at == std::string::npos ? std::string()
                                                      : ": " + all.substr(at + marker.size(), all.find('\n', at) - at - marker.size());
      throw std::runtime_error(*path + ": rejected by the runtime" + why);
    }
  });
}

}  // namespace trajcast::cli
