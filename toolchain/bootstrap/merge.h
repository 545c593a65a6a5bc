// `trajcast merge`: joins tracks CSVs (the shards of a video, several videos) into one, with a
// provenance sidecar JSON.
//
// Provenance is carried beside the tracks, not in them: each input X.csv may have X.provenance.json
// next to it (written by `trajcast bootstrap --provenance`: video, shard range, detector, settings,
// track id range), and the merge writes OUT.provenance.json (or --provenance) listing every source
// with its sequences and track id ranges, plus per sequence its video, detector and shards. A row
// of the merged CSV is traced by its (sequence, track_id). The tracks CSV format is unchanged, so
// every reader of it keeps working.
//
// Checks (each an error naming the files): the same (sequence, track_id) in two inputs (a shard
// given twice, or overlapping --frames ranges); one sequence bootstrapped from two different
// videos (equal file stems: give --sequence), or with different detector, beta or max-vehicles
// (ids would not be comparable); with --require-complete, shards of a sequence that do not tile
// the video from frame 0 to the end without gap or overlap.
//
// OpenCV-free (the CLI includes it).
#ifndef TRAJCAST_TOOLCHAIN_BOOTSTRAP_MERGE_H_
#define TRAJCAST_TOOLCHAIN_BOOTSTRAP_MERGE_H_

#include <cstddef>
#include <string>
#include <vector>

namespace trajcast::bootstrap {

struct MergeOptions {
  std::vector<std::string> inputs;
  std::string out, provenance;  // provenance empty: OUT with extension .provenance.json
  bool require_provenance = false, require_complete = false;
};

struct MergeSummary {
  size_t inputs = 0, sequences = 0, tracks = 0;
  std::string provenance;               // the path written
  std::vector<std::string> incomplete;  // "SEQ: why", per sequence whose shards do not tile its video
};

// Writes the merged CSV and its provenance atomically (nothing when a check fails); a note on
// stderr names an input that lacks an optional column the others have. Throws
// std::runtime_error naming the files.
MergeSummary MergeTracks(const MergeOptions& o);

// X.csv -> X.provenance.json.
std::string ProvenancePathFor(const std::string& csv);

}  // namespace trajcast::bootstrap

#endif  // TRAJCAST_TOOLCHAIN_BOOTSTRAP_MERGE_H_
