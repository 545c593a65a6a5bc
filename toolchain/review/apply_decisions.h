// Applying a person's keep/drop decisions (formats/decisions_csv.h) to bootstrapped tracks.
// Tracks without a decision follow UndecidedRule (default: keep, and the caller warns with a count).
#ifndef TRAJCAST_TOOLCHAIN_REVIEW_APPLY_DECISIONS_H_
#define TRAJCAST_TOOLCHAIN_REVIEW_APPLY_DECISIONS_H_

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "formats/decisions_csv.h"
#include "formats/tracks_csv.h"

namespace trajcast::review {

using formats::Decision;
using formats::DecisionRow;
using formats::DecisionsFile;

// "SEQ/ID", as messages name a track.
std::string TrackName(const std::string& sequence, int64_t id);

enum class UndecidedRule { kKeep, kDrop };
// --undecided and the summary's "undecided_rule".
inline constexpr std::pair<const char*, UndecidedRule> kUndecidedRuleNames[] = {{"keep", UndecidedRule::kKeep},
                                                                               {"drop", UndecidedRule::kDrop}};
inline const char* UndecidedRuleName(UndecidedRule rule) {
  for (const auto& [name, value] : kUndecidedRuleNames) {
    if (value == rule) return name;
  }
  return "?";
}

struct ApplyResult {
  formats::TracksFile clean;  // the input minus the dropped tracks (same columns)
  size_t kept = 0, dropped = 0;
  std::vector<std::pair<std::string, int64_t>> undecided;  // tracks with no decision (sequence, id)
};

// Applies the decisions. Throws "NAME:LINE: track SEQ/ID is not in TRACKS" for a decision on an
// unknown track (`decisions_name`, `tracks_name` are used in messages only).
ApplyResult ApplyDecisions(const formats::TracksFile& tracks, const DecisionsFile& decisions, UndecidedRule rule,
                           const std::string& decisions_name, const std::string& tracks_name);

}  // namespace trajcast::review

#endif  // TRAJCAST_TOOLCHAIN_REVIEW_APPLY_DECISIONS_H_
