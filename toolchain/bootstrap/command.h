// `trajcast bootstrap` as one library call, so that the CLI only parses flags and never sees
// OpenCV: checks every input that can be checked before a frame is read (output paths, the video,
// the truth files, then the detector, which loads and probes its model), runs the bootstrap,
// writes the tracks CSV (atomically), prints the summary and, with a truth file, the scores.
#ifndef TRAJCAST_TOOLCHAIN_BOOTSTRAP_COMMAND_H_
#define TRAJCAST_TOOLCHAIN_BOOTSTRAP_COMMAND_H_

#include <string>

#include "toolchain/bootstrap/options.h"

namespace trajcast::bootstrap {

struct BootstrapCommand {
  BootstrapOptions run;
  std::string detector;  // SPEC, see detector.h
  std::string out;       // tracks CSV
  std::string truth;     // optional: a synthetic scene's truth.csv
  std::string scene;     // optional: its scene.json (default: beside truth)
  std::string scores;    // optional: scores JSON (default: OUT with extension .scores.json)
  std::string provenance;  // optional: where the tracks came from (JSON, read by `trajcast merge`)
  std::string classes_text;  // the --classes text, as the provenance records it
  ScoreParams score;
};

// Throws std::runtime_error naming the input and the problem; nothing is written then.
void RunBootstrapCommand(BootstrapCommand c);

// `--probe`: what the workflow needs to plan shards, as JSON on stdout: the video, its sequence
// name, the container's frame estimate (exact for the files `trajcast synth` writes; a shard plan
// leaves its last shard open-ended, "A:", so that a low estimate drops nothing), rates and size.
void ProbeVideo(const BootstrapOptions& o);

}  // namespace trajcast::bootstrap

#endif  // TRAJCAST_TOOLCHAIN_BOOTSTRAP_COMMAND_H_
