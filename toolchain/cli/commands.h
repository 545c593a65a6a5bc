// One Setup function per subcommand; each lives in its own file in cli/ and registers an
// options struct and a callback on the app. Errors are thrown (std::runtime_error with a message
// naming the input and the problem) and mapped to exit codes once, in main.cc.
#ifndef TRAJCAST_TOOLCHAIN_CLI_COMMANDS_H_
#define TRAJCAST_TOOLCHAIN_CLI_COMMANDS_H_

namespace CLI {
class App;
}

namespace trajcast::cli {

// Exit codes: 0 ok, 1 runtime failure (bad input file, failed check), 2 usage error.
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

void SetupImportCommand(CLI::App& app);     // import kitti (and onnx, below)
void SetupImportOnnxCommand(CLI::App& import);  // import onnx (import_onnx.cc), under `import`
void SetupTrainCommand(CLI::App& app);      // train
void SetupEvalCommand(CLI::App& app);       // eval
void SetupExportCommand(CLI::App& app);     // export
void SetupInspectCommand(CLI::App& app);    // inspect
void SetupBootstrapCommand(CLI::App& app);  // bootstrap
void SetupReviewCommand(CLI::App& app);     // review
void SetupSynthCommand(CLI::App& app);      // synth
void SetupSimulateCommand(CLI::App& app);   // simulate (firmware_sim; built only with it)
void SetupMergeCommand(CLI::App& app);      // merge (tracks CSVs with provenance)
void SetupReportCommand(CLI::App& app);     // report

}  // namespace trajcast::cli

#endif  // TRAJCAST_TOOLCHAIN_CLI_COMMANDS_H_
