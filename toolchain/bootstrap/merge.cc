#include "toolchain/bootstrap/merge.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <utility>

#include "formats/atomic_file.h"
#include "formats/tracks_csv.h"
#include "host/version.h"

namespace trajcast::bootstrap {
namespace {

using Json = nlohmann::json;

Json ReadJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot be read");
  try {
    return Json::parse(in);
  } catch (const Json::exception& e) {
    throw std::runtime_error(path + ": not valid JSON (" + e.what() + ")");
  }
}

struct Shard {
  int64_t first = 0, end = -1;  // end -1: to the end of the video
  std::string source;
};

struct SequenceInfo {
  Json first_prov;  // the first provenance seen for the sequence
  std::string first_source;
  std::vector<Shard> shards;
  bool all_have_provenance = true;
  size_t tracks = 0;
};

// Why the shards of a sequence do not tile its video from frame 0 to the end; empty when they do.
// Tiled: starts at 0, each shard starts where the previous ended, the last is open-ended.
std::string TilingGap(const SequenceInfo& info) {
  std::string gap;
  int64_t at = 0;
  for (const Shard& sh : info.shards) {
    if (at < 0) return sh.source + " starts at " + std::to_string(sh.first) + " after an open-ended shard";
    if (sh.first != at) {
      return sh.first > at ? "frames " + std::to_string(at) + ".." + std::to_string(sh.first) + " are in no shard"
                           : sh.source + " overlaps the previous shard";
    }
    at = sh.end;
  }
  if (info.shards.empty()) return "no provenance";
  if (at >= 0) return "no shard reaches the end of the video (the last ends at " + std::to_string(at) + ")";
  if (!info.all_have_provenance) return "some of its inputs have no provenance";
  return "";
}

class Merger {
 public:
  explicit Merger(const MergeOptions& o) : o_(o) {
    merged_.has_score = merged_.has_class = merged_.has_failed = merged_.has_kl = merged_.has_lost = true;
  }
  void Add(const std::string& path);
  void NoteDroppedColumns() const;
  // Sorts the tracks; per sequence its video, detector, track count, shards and completeness.
  Json Sequences(std::vector<std::string>* incomplete);
  const formats::TracksFile& merged() const { return merged_; }
  const Json& sources() const { return sources_; }
  size_t sequence_count() const { return sequences_.size(); }

 private:
  using IdRanges = std::map<std::string, std::pair<int64_t, int64_t>>;  // per sequence: id range in one file
  void TrackColumns(const formats::TracksFile& f, const std::string& path);
  void AddProvenance(const Json& prov, const std::string& path, const std::string& prov_path, const IdRanges& ids);

  // An optional column is kept only if every input has it; say so when one input drops it.
  static constexpr size_t kOptionalColumns = 5;
  static constexpr const char* kColumnNames[kOptionalColumns] = {"score", "class", "failed", "kl_positive,kl_negative",
                                                                 "lost"};
  const MergeOptions& o_;
  formats::TracksFile merged_;
  std::map<std::pair<std::string, int64_t>, std::string> owner_;  // (sequence, id) -> input
  Json sources_ = Json::array();
  std::map<std::string, SequenceInfo> sequences_;
  bool column_seen_[kOptionalColumns] = {};
  std::string column_missing_in_[kOptionalColumns];
};

void Merger::Add(const std::string& path) {
  formats::TracksFile f = formats::ReadTracksCsv(path);
  const std::string prov_path = ProvenancePathFor(path);
  Json prov;
  if (std::filesystem::exists(prov_path)) {
    prov = ReadJson(prov_path);
  } else if (o_.require_provenance) {
    throw std::runtime_error(path + ": no provenance file '" + prov_path + "' (--require-provenance)");
  }
  TrackColumns(f, path);
  IdRanges ids;
  size_t rows = 0;
  for (formats::Track& t : f.tracks) {
    const auto [it, fresh] = owner_.emplace(std::make_pair(t.sequence, t.track_id), path);
    if (!fresh) {
      throw std::runtime_error(path + ": track " + t.sequence + "/" + std::to_string(t.track_id) + " is also in " +
                               it->second + " (a shard given twice, or overlapping --frames ranges)");
    }
    auto [r, first_seen] = ids.emplace(t.sequence, std::make_pair(t.track_id, t.track_id));
    if (!first_seen) r->second = {std::min(r->second.first, t.track_id), std::max(r->second.second, t.track_id)};
    rows += t.observations.size();
    merged_.tracks.push_back(std::move(t));
  }
  if (!prov.is_null()) {
    AddProvenance(prov, path, prov_path, ids);
  } else {
    for (const auto& [s, range] : ids) sequences_[s].all_have_provenance = false;
  }
  Json src = {{"file", path}, {"rows", rows}, {"provenance", prov.is_null() ? Json() : Json(prov_path)},
              {"bootstrap", prov}};
  Json seqs = Json::object();
  for (const auto& [s, range] : ids) seqs[s] = {{"track_ids", {range.first, range.second}}};
  src["sequences"] = seqs;
  sources_.push_back(src);
}

void Merger::TrackColumns(const formats::TracksFile& f, const std::string& path) {
  const bool has[kOptionalColumns] = {f.has_score, f.has_class, f.has_failed, f.has_kl, f.has_lost};
  for (size_t c = 0; c < kOptionalColumns; ++c) {
    if (has[c]) {
      column_seen_[c] = true;
    } else if (column_missing_in_[c].empty()) {
      column_missing_in_[c] = path;
    }
  }
  merged_.has_score = merged_.has_score && f.has_score;
  merged_.has_class = merged_.has_class && f.has_class;
  merged_.has_failed = merged_.has_failed && f.has_failed;
  merged_.has_kl = merged_.has_kl && f.has_kl;
  merged_.has_lost = merged_.has_lost && f.has_lost;
}

void Merger::AddProvenance(const Json& prov, const std::string& path, const std::string& prov_path,
                           const IdRanges& ids) {
  // A bootstrap provenance names one sequence; an empty shard has tracks in none.
  const std::string seq = prov.value("sequence", std::string());
  if (seq.empty()) throw std::runtime_error(prov_path + ": no \"sequence\"");
  for (const auto& [s, range] : ids) {
    if (s != seq) throw std::runtime_error(path + ": sequence '" + s + "' but its provenance " + prov_path + " says '" + seq + "'");
  }
  SequenceInfo& info = sequences_[seq];
  if (info.first_prov.is_null()) {
    info.first_prov = prov, info.first_source = path;
  } else {
    for (const char* k : {"video", "detector", "beta", "max_vehicles", "alpha", "fps"}) {
      if (info.first_prov.value(k, Json()) != prov.value(k, Json())) {
        throw std::runtime_error(path + ": sequence '" + seq + "' has " + k + " " + prov.value(k, Json()).dump() +
                                 " but " + info.first_source + " has " + info.first_prov.value(k, Json()).dump() +
                                 (std::string(k) == "video" ? " (two videos with one file stem: give --sequence)" : ""));
      }
    }
  }
  const Json fr = prov.value("frames", Json::object());
  Shard sh;
  sh.first = fr.value("first", int64_t{0});
  sh.end = fr.contains("end") && !fr["end"].is_null() ? fr["end"].get<int64_t>() : -1;
  sh.source = path;
  info.shards.push_back(sh);
}

void Merger::NoteDroppedColumns() const {
  for (size_t c = 0; c < kOptionalColumns; ++c) {
    if (column_seen_[c] && !column_missing_in_[c].empty()) {
      std::fprintf(stderr, "trajcast merge: note: %s has no %s column, so the merged file has none\n",
                   column_missing_in_[c].c_str(), kColumnNames[c]);
    }
  }
}

Json Merger::Sequences(std::vector<std::string>* incomplete) {
  std::sort(merged_.tracks.begin(), merged_.tracks.end(), [](const formats::Track& a, const formats::Track& b) {
    return a.sequence != b.sequence ? a.sequence < b.sequence : a.track_id < b.track_id;
  });
  for (const formats::Track& t : merged_.tracks) ++sequences_[t.sequence].tracks;
  Json per_seq = Json::object();
  for (auto& [seq, info] : sequences_) {
    std::sort(info.shards.begin(), info.shards.end(), [](const Shard& a, const Shard& b) { return a.first < b.first; });
    const std::string gap = TilingGap(info);
    Json shards = Json::array();
    for (const Shard& sh : info.shards) {
      shards.push_back({{"first", sh.first}, {"end", sh.end < 0 ? Json() : Json(sh.end)}, {"file", sh.source}});
    }
    per_seq[seq] = {{"video", info.first_prov.is_null() ? Json() : info.first_prov.value("video", Json())},
                    {"detector", info.first_prov.is_null() ? Json() : info.first_prov.value("detector", Json())},
                    {"tracks", info.tracks},
                    {"shards", shards},
                    {"complete", gap.empty()}};
    if (!gap.empty()) {
      per_seq[seq]["incomplete"] = gap;
      incomplete->push_back(seq + ": " + gap);
    }
  }
  return per_seq;
}

}  // namespace

std::string ProvenancePathFor(const std::string& csv) {
  return std::filesystem::path(csv).replace_extension(".provenance.json").string();
}

MergeSummary MergeTracks(const MergeOptions& o) {
  if (o.inputs.empty()) throw std::runtime_error("merge: no input tracks CSV");
  MergeSummary summary;
  summary.provenance = o.provenance.empty() ? ProvenancePathFor(o.out) : o.provenance;
  Merger merger(o);
  for (const std::string& path : o.inputs) merger.Add(path);
  merger.NoteDroppedColumns();
  const Json per_seq = merger.Sequences(&summary.incomplete);
  if (o.require_complete && !summary.incomplete.empty()) {
    std::string msg = "merge: --require-complete: ";
    for (size_t i = 0; i < summary.incomplete.size(); ++i) msg += (i ? "; " : "") + summary.incomplete[i];
    throw std::runtime_error(msg);
  }
  formats::WriteTracksCsv(o.out, merger.merged());
  const Json p = {{"tool", std::string("trajcast ") + kToolVersion},
                  {"tracks", o.out},
                  {"track_count", merger.merged().tracks.size()},
                  {"sequences", per_seq},
                  {"sources", merger.sources()}};
  formats::WriteFileAtomically(summary.provenance, p.dump(2) + "\n");
  summary.inputs = o.inputs.size();
  summary.sequences = merger.sequence_count();
  summary.tracks = merger.merged().tracks.size();
  return summary;
}

}  // namespace trajcast::bootstrap
