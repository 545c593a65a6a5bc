#include "toolchain/review/review.h"

#include <charconv>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include <nlohmann/json.hpp>

#include "formats/atomic_file.h"

namespace trajcast::review {
namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  return s;
}

std::vector<std::string_view> Split(std::string_view line) {
  std::vector<std::string_view> out;
  size_t start = 0;
  for (;;) {
    const size_t comma = line.find(',', start);
    out.push_back(Trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) return out;
    start = comma + 1;
  }
}

[[noreturn]] void Fail(const std::string& name, size_t line, const std::string& what) {
  throw std::runtime_error(name + ":" + std::to_string(line) + ": " + what);
}

std::string TrackName(const std::string& sequence, int64_t id) { return sequence + "/" + std::to_string(id); }

}  // namespace

DecisionsFile ParseDecisionsCsv(const std::string& text, const std::string& name) {
  enum { kSequence, kTrackId, kDecision, kLabel, kNum };
  static const char* const kNames[kNum] = {"sequence", "track_id", "decision", "label"};
  DecisionsFile file;
  int index_of[kNum] = {-1, -1, -1, -1};
  size_t num_fields = 0;
  bool have_header = false;
  std::map<std::pair<std::string, int64_t>, size_t> line_of;
  std::istringstream in(text);
  std::string raw;
  size_t line = 0;
  while (std::getline(in, raw)) {
    ++line;
    const std::string_view trimmed = Trim(raw);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    const auto fields = Split(trimmed);
    if (!have_header) {
      for (size_t i = 0; i < fields.size(); ++i) {
        int c = 0;
        while (c < kNum && fields[i] != kNames[c]) ++c;
        if (c == kNum) {
          Fail(name, line, "unknown column '" + std::string(fields[i]) + "' (expected sequence,track_id,decision and optionally label)");
        }
        if (index_of[c] >= 0) Fail(name, line, "column '" + std::string(fields[i]) + "' appears twice");
        index_of[c] = static_cast<int>(i);
      }
      for (int c = 0; c < kLabel; ++c) {
        if (index_of[c] < 0) Fail(name, line, std::string("header lacks the required column '") + kNames[c] + "'");
      }
      file.has_label = index_of[kLabel] >= 0;
      num_fields = fields.size();
      have_header = true;
      continue;
    }
    if (fields.size() != num_fields) {
      Fail(name, line, "expected " + std::to_string(num_fields) + " fields, found " + std::to_string(fields.size()));
    }
    auto field = [&](int c) { return fields[static_cast<size_t>(index_of[c])]; };
    DecisionRow row;
    row.line = line;
    row.sequence = std::string(field(kSequence));
    if (row.sequence.empty()) Fail(name, line, "column 'sequence' is empty");
    const std::string_view id = field(kTrackId);
    const auto [p, ec] = std::from_chars(id.data(), id.data() + id.size(), row.track_id);
    if (id.empty() || ec != std::errc() || p != id.data() + id.size()) {
      Fail(name, line, "column 'track_id': '" + std::string(id) + "' is not an integer");
    }
    const std::string_view d = field(kDecision);
    if (d == "keep") {
      row.decision = Decision::kKeep;
    } else if (d == "drop") {
      row.decision = Decision::kDrop;
    } else {
      Fail(name, line, "column 'decision': '" + std::string(d) + "' is not keep or drop");
    }
    if (file.has_label) {
      const std::string_view l = field(kLabel);
      if (l == "failed") {
        row.human_failed = true;
      } else if (l == "ok") {
        row.human_failed = false;
      } else if (!l.empty()) {
        Fail(name, line, "column 'label': '" + std::string(l) + "' is not failed, ok or empty");
      }
    }
    const auto key = std::make_pair(row.sequence, row.track_id);
    const auto [it, inserted] = line_of.emplace(key, line);
    if (!inserted) {
      Fail(name, line, "track " + TrackName(row.sequence, row.track_id) + " already has a decision on line " +
                           std::to_string(it->second));
    }
    file.rows.push_back(std::move(row));
  }
  if (!have_header) throw std::runtime_error(name + ": empty file (no header row)");
  return file;
}

DecisionsFile ReadDecisionsCsv(const std::string& path) {
  const std::vector<uint8_t> bytes = formats::ReadFileBytes(path);
  return ParseDecisionsCsv(std::string(bytes.begin(), bytes.end()), path);
}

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
  std::map<std::pair<std::string, int64_t>, bool> failed_of;
  for (const formats::Track& t : tracks.tracks) failed_of[{t.sequence, t.track_id}] = t.failed;
  for (const DecisionRow& row : decisions.rows) {
    if (!row.human_failed) continue;
    const auto it = failed_of.find({row.sequence, row.track_id});
    if (it == failed_of.end()) {
      throw std::runtime_error("track " + TrackName(row.sequence, row.track_id) + " is not in " + tracks_name);
    }
    const bool automatic = it->second, human = *row.human_failed;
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
  j["undecided_rule"] = rule == UndecidedRule::kKeep ? "keep" : "drop";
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
  }
  return j.dump(2) + "\n";
}

}  // namespace trajcast::review
