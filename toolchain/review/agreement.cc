#include "toolchain/review/agreement.h"

#include <map>
#include <stdexcept>
#include <utility>

#include <nlohmann/json.hpp>

namespace trajcast::review {

Agreement ComputeAgreement(const Confusion& c) {
  Agreement a;
  a.confusion = c;
  const double tp = static_cast<double>(c.tp), fp = static_cast<double>(c.fp);
  const double fn = static_cast<double>(c.fn), tn = static_cast<double>(c.tn);
  const double n = tp + fp + fn + tn;
  if (tp + fp > 0) a.precision = tp / (tp + fp);
  if (tp + fn > 0) a.recall = tp / (tp + fn);
  if (2 * tp + fp + fn > 0) a.f1 = 2 * tp / (2 * tp + fp + fn);
  if (n > 0) {
    a.accuracy = (tp + tn) / n;
    // pe from integer products, so that "every track in one class" gives exactly pe = 1.
    const int64_t pe_num = (c.tp + c.fp) * (c.tp + c.fn) + (c.fn + c.tn) * (c.fp + c.tn);
    const int64_t n2 = c.total() * c.total();
    if (pe_num != n2) {
      const double pe = static_cast<double>(pe_num) / static_cast<double>(n2);
      a.kappa = (*a.accuracy - pe) / (1 - pe);
    }
  }
  return a;
}

Confusion CompareWithLabels(const formats::TracksFile& tracks, const DecisionsFile& decisions,
                            const std::string& tracks_name) {
  Confusion c;
  bool any_label = false;
  for (const DecisionRow& row : decisions.rows) any_label = any_label || row.human_failed.has_value();
  if (!any_label) return c;
  if (!tracks.has_failed) {
    throw std::runtime_error(tracks_name + ": has no 'failed' column, so the automatic test cannot be compared with the labels");
  }
  std::map<std::pair<std::string, int64_t>, std::pair<bool, bool>> failed_of;  // (failed, lost)
  for (const formats::Track& t : tracks.tracks) failed_of[{t.sequence, t.track_id}] = {t.failed, t.lost};
  for (const DecisionRow& row : decisions.rows) {
    if (!row.human_failed) continue;
    const auto it = failed_of.find({row.sequence, row.track_id});
    if (it == failed_of.end()) {
      throw std::runtime_error("track " + TrackName(row.sequence, row.track_id) + " is not in " + tracks_name);
    }
    const bool automatic = it->second.first, human = *row.human_failed;
    if (it->second.second) {  // the tracker's own loss: no check judged it
      ++c.mil_lost;
      c.mil_lost_human_failed += human ? 1 : 0;
      continue;
    }
    if (automatic && human) ++c.tp;
    if (automatic && !human) ++c.fp;
    if (!automatic && human) ++c.fn;
    if (!automatic && !human) ++c.tn;
  }
  return c;
}

std::string SummaryJson(const ApplyResult& applied, UndecidedRule rule, const std::optional<Agreement>& agreement) {
  using Json = nlohmann::ordered_json;
  Json j;
  j["tracks"] = applied.kept + applied.dropped;
  j["kept"] = applied.kept;
  j["dropped"] = applied.dropped;
  j["undecided"] = applied.undecided.size();
  j["undecided_rule"] = UndecidedRuleName(rule);
  j["labelled"] = agreement ? agreement->confusion.total() : 0;
  if (agreement) {
    const Confusion& c = agreement->confusion;
    auto value = [](const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); };
    j["positive_class"] = "failed";
    j["confusion"] = {{"tp", c.tp}, {"fp", c.fp}, {"fn", c.fn}, {"tn", c.tn}};
    j["precision"] = value(agreement->precision);
    j["recall"] = value(agreement->recall);
    j["f1"] = value(agreement->f1);
    j["accuracy"] = value(agreement->accuracy);
    j["kappa"] = value(agreement->kappa);
    j["mil_lost"] = {{"labelled", c.mil_lost}, {"human_failed", c.mil_lost_human_failed},
                     {"note", "tracks the tracker lost: flagged automatically, left out of the table"}};
  }
  return j.dump(2) + "\n";
}

}  // namespace trajcast::review
