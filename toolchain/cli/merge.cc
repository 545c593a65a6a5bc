// `trajcast merge`: joins tracks CSVs (the shards of a video, several videos) into one, with a
// provenance sidecar JSON (toolchain/bootstrap/merge.h says what it checks and writes).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <string>

#include "toolchain/bootstrap/merge.h"
#include "toolchain/cli/commands.h"

namespace trajcast::cli {

void SetupMergeCommand(CLI::App& app) {
  auto opt = std::make_shared<bootstrap::MergeOptions>();
  CLI::App* sub = app.add_subcommand(
      "merge", "Join tracks CSVs (shards of a video, several videos) into one, with a provenance JSON beside it");
  sub->add_option("inputs", opt->inputs, "Tracks CSVs; X.provenance.json beside X.csv is read when present")
      ->required();
  sub->add_option("--out", opt->out, "Merged tracks CSV, sorted by (sequence, track_id); written atomically")
      ->required();
  sub->add_option("--provenance", opt->provenance, "Provenance JSON (default: OUT with extension .provenance.json)");
  sub->add_flag("--require-provenance", opt->require_provenance, "Fail if an input has no provenance JSON");
  sub->add_flag("--require-complete", opt->require_complete,
                "Fail unless the shards of every sequence tile its video from frame 0 to the end");
  sub->callback([opt] {
    const bootstrap::MergeSummary s = bootstrap::MergeTracks(*opt);
    std::printf("merge: %zu inputs, %zu sequences, %zu tracks -> %s (provenance %s)\n", s.inputs, s.sequences, s.tracks,
                opt->out.c_str(), s.provenance.c_str());
    for (const std::string& line : s.incomplete) std::printf("merge: warning: incomplete %s\n", line.c_str());
  });
}

}  // namespace trajcast::cli
