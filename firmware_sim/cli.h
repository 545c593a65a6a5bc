// The command line of `firmware_sim` and `trajcast simulate` (same flags, same behaviour).
#ifndef TRAJCAST_FIRMWARE_SIM_CLI_H_
#define TRAJCAST_FIRMWARE_SIM_CLI_H_

#include <string>

#include "firmware_sim/feed.h"
#include "firmware_sim/simulator.h"

namespace CLI {
class App;
}

namespace trajcast::firmware_sim {

struct CommandLine {
  std::string model, tracks, kitti, report, histogram_png;
  SimOptions sim;
  FaultOptions faults;
  bool quiet = false;
};

// Registers every flag on app (CLI11 checks ranges; a bad flag is a usage error, exit 2).
void AddSimulateOptions(CLI::App& app, CommandLine& cl);

// Reads the inputs, replays, writes the PNG (if asked) and then report.json, both atomically, and
// prints a summary. Throws std::runtime_error naming the input and the problem (a model the
// runtime rejects names the runtime's status); nothing is written then.
void RunSimulate(const CommandLine& cl);

}  // namespace trajcast::firmware_sim

#endif  // TRAJCAST_FIRMWARE_SIM_CLI_H_
