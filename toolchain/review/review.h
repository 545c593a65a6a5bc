// trajcast_review: a person's keep/drop decisions on bootstrapped tracks, and the agreement of the
// automatic tracking-failure test with human labels.
//
// decisions.csv (header required; columns in any order; '#' lines and blank lines are skipped):
//
//   sequence,track_id,decision[,label]
//
// - sequence, track_id: a track of tracks.csv (every row must name one; each track at most once).
// - decision: keep | drop (lower case).
// - label (optional column; a cell may be empty = not labelled): failed | ok, the person's judgement
//   of whether the tracker failed on that track. Labelled tracks are compared with the automatic
//   `failed` flag of tracks.csv; "failed" is the positive class.
// Tracks without a decision follow UndecidedRule (default: keep, and the caller warns with a count).
#ifndef TRAJCAST_TOOLCHAIN_REVIEW_REVIEW_H_
#define TRAJCAST_TOOLCHAIN_REVIEW_REVIEW_H_

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "formats/tracks_csv.h"

namespace trajcast::review {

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

enum class UndecidedRule { kKeep, kDrop };

struct ApplyResult {
  formats::TracksFile clean;  // the input minus the dropped tracks (same columns)
  size_t kept = 0, dropped = 0;
  std::vector<std::pair<std::string, int64_t>> undecided;  // tracks with no decision (sequence, id)
};

// Applies the decisions. Throws "NAME:LINE: track SEQ/ID is not in TRACKS" for a decision on an
// unknown track (`decisions_name`, `tracks_name` are used in messages only).
ApplyResult ApplyDecisions(const formats::TracksFile& tracks, const DecisionsFile& decisions, UndecidedRule rule,
                           const std::string& decisions_name, const std::string& tracks_name);

// The 2x2 table of the automatic test (rows) against the human labels (columns); positive = failed.
struct Confusion {
  int64_t tp = 0;  // automatic failed, human failed
  int64_t fp = 0;  // automatic failed, human ok
  int64_t fn = 0;  // automatic ok, human failed
  int64_t tn = 0;  // automatic ok, human ok
  int64_t total() const { return tp + fp + fn + tn; }
};

// Agreement statistics; a value is empty when it is undefined (0/0):
// precision = tp/(tp+fp), recall = tp/(tp+fn), F1 = 2tp/(2tp+fp+fn), accuracy = (tp+tn)/n,
// Cohen's kappa = (po - pe)/(1 - pe) with po = accuracy and
// pe = ((tp+fp)(tp+fn) + (fn+tn)(fp+tn))/n^2; undefined when pe = 1 (both raters put every track in
// the same one class) or n = 0. If one rater uses one class only and the other both, kappa = 0.
struct Agreement {
  Confusion confusion;
  std::optional<double> precision, recall, f1, accuracy, kappa;
};
Agreement ComputeAgreement(const Confusion& c);

// Compares the `failed` flag of every labelled track with its label. Throws if labels exist but
// tracks.csv has no `failed` column.
Confusion CompareWithLabels(const formats::TracksFile& tracks, const DecisionsFile& decisions,
                            const std::string& tracks_name);

// {"tracks", "kept", "dropped", "undecided", "undecided_rule", "labelled", and when labels exist
// "positive_class": "failed", "confusion": {tp, fp, fn, tn}, "precision", "recall", "f1", "accuracy",
// "kappa" (null when undefined)}, pretty-printed.
std::string SummaryJson(const ApplyResult& applied, UndecidedRule rule, const std::optional<Agreement>& agreement);

}  // namespace trajcast::review

#endif  // TRAJCAST_TOOLCHAIN_REVIEW_REVIEW_H_
