// trajcast: the offline toolchain. Bootstraps trajectories from video, trains and evaluates
// forecasters, exports them for the runtime, and replays tracks through the runtime.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>

#include "toolchain/cli/commands.h"
#include "host/version.h"

int main(int argc, char** argv) {
  CLI::App app{"trajcast: vehicle trajectory forecasting from a dashcam (offline toolchain)"};
  app.set_version_flag("--version", trajcast::VersionLine("trajcast"));
  app.require_subcommand(1);
  // A usage error is one line: the problem, and where the flags are listed.
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("trajcast: error: ") + e.what() + " (--help lists the flags)\n";
  });
  // BEGIN subcommands (keep one line per command; each part adds its own)
  trajcast::cli::SetupImportCommand(app);
  trajcast::cli::SetupTrainCommand(app);
  trajcast::cli::SetupEvalCommand(app);
  trajcast::cli::SetupExportCommand(app);
  trajcast::cli::SetupInspectCommand(app);
  trajcast::cli::SetupSynthCommand(app);
  trajcast::cli::SetupReviewCommand(app);
  trajcast::cli::SetupBootstrapCommand(app);
  trajcast::cli::SetupMergeCommand(app);
#if TRAJCAST_HAVE_SIMULATE
  trajcast::cli::SetupSimulateCommand(app);  // only where firmware_sim is built
#endif
  trajcast::cli::SetupReportCommand(app);
  // END subcommands
  // CLI11 reports a word it does not know as "A subcommand is required": name it and the commands.
  if (argc > 1 && argv[1][0] != '-') {
    std::string names;
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
      known = known || sub->check_name(argv[1]);
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      std::fprintf(stderr, "trajcast: error: unknown command '%s' (commands: %s; --help lists them)\n", argv[1],
                   names.c_str());
      return trajcast::cli::kExitUsage;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : trajcast::cli::kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trajcast: error: %s\n", e.what());
    return trajcast::cli::kExitFailure;
  }
  return 0;
}
