// decisions.csv: a person's keep/drop decisions on bootstrapped tracks (`trajcast review` reads
// it; toolchain/review applies it and scores the automatic failure test against its labels).
//
// Header required; columns in any order; '#' lines and blank lines are skipped (formats/csv.h):
//
//   sequence,track_id,decision[,label]
//
// - sequence, track_id: a track of tracks.csv (every row must name one; each track at most once).
// - decision: keep | drop (lower case).
// - label (optional column; a cell may be empty = not labelled): failed | ok, the person's judgement
//   of whether the tracker failed on that track; "failed" is the positive class.
#ifndef TRAJCAST_FORMATS_DECISIONS_CSV_H_
#define TRAJCAST_FORMATS_DECISIONS_CSV_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace trajcast::formats {

enum class Decision { kKeep, kDrop };

struct DecisionRow {
  std::string sequence;
  int64_t track_id = 0;
  Decision decision = Decision::kKeep;
  std::optional<bool> human_failed;  // the label column: true = "failed", false = "ok"
  size_t line = 0;                   // 1-based line in the file, for messages
};

struct DecisionsFile {
  std::vector<DecisionRow> rows;  // in file order
  bool has_label = false;
};

// Parses decisions.csv. Throws std::runtime_error "NAME:LINE: problem" (missing or unknown column,
// wrong field count, bad track_id, bad decision or label value, the same track twice).
DecisionsFile ParseDecisionsCsv(const std::string& text, const std::string& name);
DecisionsFile ReadDecisionsCsv(const std::string& path);

}  // namespace trajcast::formats

#endif  // TRAJCAST_FORMATS_DECISIONS_CSV_H_
