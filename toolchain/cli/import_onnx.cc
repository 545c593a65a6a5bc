// trajcast import onnx --model M.onnx --out M.tcm [--meta FILE.json] [--no-fold]
#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>

#include "toolchain/cli/commands.h"
#include "toolchain/onnx/onnx.h"

namespace trajcast::cli {

void SetupImportOnnxCommand(CLI::App& import) {
  auto opt = std::make_shared<onnx_io::ImportOptions>();
  CLI::App* cmd = import.add_subcommand(
      "onnx", "An ONNX model (PyTorch's torch.onnx.export, opsets 11-17) to a model file: mapped to the runtime's "
              "layers, folded when linear, checked against the graph evaluated in double (docs/ONNX.md)");
  cmd->add_option("--model", opt->model, "ONNX file to read")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", opt->out, "model file to write (.tcm)")->required();
  cmd->add_option("--meta", opt->meta, "JSON object of the trajcast.* metadata keys (beside or instead of the "
                                       "model's metadata_props; a key in both must agree)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--no-fold", opt->no_fold, "keep the layers; by default a linear model is folded as `export` does");
  cmd->add_option("--tolerance", opt->tolerance,
                  "largest allowed relative error of the runtime's forecasts against the graph in double")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->callback([opt] {
    for (const std::string& line : onnx_io::ImportOnnxFile(*opt)) std::cout << line << "\n";
  });
}

}  // namespace trajcast::cli
