// Agreement of the automatic tracking-failure test with a person's labels (decisions.csv's label
// column), and the JSON summary `trajcast review --json` writes.
#ifndef TRAJCAST_TOOLCHAIN_REVIEW_AGREEMENT_H_
#define TRAJCAST_TOOLCHAIN_REVIEW_AGREEMENT_H_

#include <cstdint>
#include <optional>
#include <string>

#include "formats/decisions_csv.h"
#include "formats/tracks_csv.h"
#include "toolchain/review/apply_decisions.h"

namespace trajcast::review {

// The 2x2 table of the automatic test (rows) against the human labels (columns); positive = failed.
struct Confusion {
  int64_t tp = 0;  // automatic failed, human failed
  int64_t fp = 0;  // automatic failed, human ok
  int64_t fn = 0;  // automatic ok, human failed
  int64_t tn = 0;  // automatic ok, human ok
  // Labelled tracks the tracker itself lost (tracks CSV `lost`): flagged without any check having
  // judged them, so they are left out of the table (a free true positive otherwise) and counted here.
  int64_t mil_lost = 0, mil_lost_human_failed = 0;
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

// Compares the `failed` flag of every labelled track with its label, leaving out the tracks the
// tracker lost (`lost` column; counted in mil_lost). Throws if labels exist but
// tracks.csv has no `failed` column.
Confusion CompareWithLabels(const formats::TracksFile& tracks, const DecisionsFile& decisions,
                            const std::string& tracks_name);

// {"tracks", "kept", "dropped", "undecided", "undecided_rule", "labelled", and when labels exist
// "positive_class": "failed", "confusion": {tp, fp, fn, tn}, "precision", "recall", "f1", "accuracy",
// "kappa" (null when undefined), "mil_lost": {"labelled", "human_failed"}}, pretty-printed.
std::string SummaryJson(const ApplyResult& applied, UndecidedRule rule, const std::optional<Agreement>& agreement);

}  // namespace trajcast::review

#endif  // TRAJCAST_TOOLCHAIN_REVIEW_AGREEMENT_H_
