// firmware_sim: replays tracks through the trajcast runtime frame by frame, as an ECU would run it,
// and writes report.json. The same command is `trajcast simulate`. See firmware_sim/README.md.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>

#include "firmware_sim/cli.h"
#include "host/version.h"

int main(int argc, char** argv) {
  CLI::App app{"firmware_sim: replay tracks through the trajcast runtime under a per-frame deadline"};
  app.set_version_flag("--version", trajcast::VersionLine("firmware_sim"));
  trajcast::firmware_sim::CommandLine cl;
  trajcast::firmware_sim::AddSimulateOptions(app, cl);
  // A usage error is one line: the problem, and where the flags are listed.
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("firmware_sim: error: ") + e.what() + " (--help lists the flags)\n";
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    trajcast::firmware_sim::RunSimulate(cl);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "firmware_sim: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
