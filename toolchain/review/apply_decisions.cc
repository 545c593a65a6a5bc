#include "toolchain/review/apply_decisions.h"

#include <map>
#include <stdexcept>

namespace trajcast::review {
namespace {

[[noreturn]] void Fail(const std::string& name, size_t line, const std::string& what) {
  throw std::runtime_error(name + ":" + std::to_string(line) + ": " + what);
}

}  // namespace

std::string TrackName(const std::string& sequence, int64_t id) { return sequence + "/" + std::to_string(id); }

ApplyResult ApplyDecisions(const formats::TracksFile& tracks, const DecisionsFile& decisions, UndecidedRule rule,
                           const std::string& decisions_name, const std::string& tracks_name) {
  std::map<std::pair<std::string, int64_t>, const DecisionRow*> decision_of;
  std::map<std::pair<std::string, int64_t>, bool> known;
  for (const formats::Track& t : tracks.tracks) known[{t.sequence, t.track_id}] = true;
  for (const DecisionRow& row : decisions.rows) {
    if (!known.count({row.sequence, row.track_id})) {
      Fail(decisions_name, row.line, "track " + TrackName(row.sequence, row.track_id) + " is not in " + tracks_name);
    }
    decision_of[{row.sequence, row.track_id}] = &row;
  }
  ApplyResult r;
  r.clean.has_score = tracks.has_score;
  r.clean.has_class = tracks.has_class;
  r.clean.has_failed = tracks.has_failed;
  r.clean.has_kl = tracks.has_kl;
  r.clean.has_lost = tracks.has_lost;
  for (const formats::Track& t : tracks.tracks) {
    const auto it = decision_of.find({t.sequence, t.track_id});
    bool keep = rule == UndecidedRule::kKeep;
    if (it == decision_of.end()) {
      r.undecided.emplace_back(t.sequence, t.track_id);
    } else {
      keep = it->second->decision == Decision::kKeep;
    }
    if (keep) {
      r.clean.tracks.push_back(t);
      ++r.kept;
    } else {
      ++r.dropped;
    }
  }
  return r;
}

}  // namespace trajcast::review
