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
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "formats/atomic_file.h"
#include "formats/tracks_csv.h"
#include "toolchain/cli/commands.h"
#include "host/version.h"

namespace trajcast::cli {
namespace {

struct MergeOptions {
  std::vector<std::string> inputs;
  std::string out, provenance;
  bool require_provenance = false, require_complete = false;
};

std::string ProvenancePathFor(const std::string& csv) {
  return std::filesystem::path(csv).replace_extension(".provenance.json").string();
}

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot be read");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path + ": not valid JSON (" + e.what() + ")");
  }
}

struct Shard {
  int64_t first = 0, end = -1;  // end -1: to the end of the video
  std::string source;
};

void RunMerge(const MergeOptions& o) {
  namespace fs = std::filesystem;
  if (o.inputs.empty()) throw std::runtime_error("merge: no input tracks CSV");
  const std::string prov_out = o.provenance.empty() ? ProvenancePathFor(o.out) : o.provenance;

  formats::TracksFile merged;
  merged.has_score = merged.has_class = merged.has_failed = merged.has_kl = merged.has_lost = true;
  std::map<std::pair<std::string, int64_t>, std::string> owner;  // (sequence, id) -> input
  nlohmann::json sources = nlohmann::json::array();
  struct SequenceInfo {
    nlohmann::json first_prov;  // the first provenance seen for the sequence
    std::string first_source;
    std::vector<Shard> shards;
    bool all_have_provenance = true;
    size_t tracks = 0;
  };
  std::map<std::string, SequenceInfo> sequences;

  // An optional column is kept only if every input has it; say so when one input drops it.
  constexpr size_t kOptionalColumns = 5;
  const char* const column_names[kOptionalColumns] = {"score", "class", "failed", "kl_positive,kl_negative", "lost"};
  bool column_seen[kOptionalColumns] = {};
  std::string column_missing_in[kOptionalColumns];
  for (const std::string& path : o.inputs) {
    formats::TracksFile f = formats::ReadTracksCsv(path);
    const std::string prov_path = ProvenancePathFor(path);
    nlohmann::json prov;
    if (fs::exists(prov_path)) {
      prov = ReadJson(prov_path);
    } else if (o.require_provenance) {
      throw std::runtime_error(path + ": no provenance file '" + prov_path + "' (--require-provenance)");
    }
    const bool has[kOptionalColumns] = {f.has_score, f.has_class, f.has_failed, f.has_kl, f.has_lost};
    for (size_t c = 0; c < kOptionalColumns; ++c) {
      if (has[c]) {
        column_seen[c] = true;
      } else if (column_missing_in[c].empty()) {
        column_missing_in[c] = path;
      }
    }
    merged.has_score = merged.has_score && f.has_score;
    merged.has_class = merged.has_class && f.has_class;
    merged.has_failed = merged.has_failed && f.has_failed;
    merged.has_kl = merged.has_kl && f.has_kl;
    merged.has_lost = merged.has_lost && f.has_lost;

    std::map<std::string, std::pair<int64_t, int64_t>> ids;  // per sequence: id range in this file
    size_t rows = 0;
    for (formats::Track& t : f.tracks) {
      const auto key = std::make_pair(t.sequence, t.track_id);
      const auto [it, fresh] = owner.emplace(key, path);
      if (!fresh) {
        throw std::runtime_error(path + ": track " + t.sequence + "/" + std::to_string(t.track_id) + " is also in " +
                                 it->second + " (a shard given twice, or overlapping --frames ranges)");
      }
      auto [r, first_seen] = ids.emplace(t.sequence, std::make_pair(t.track_id, t.track_id));
      if (!first_seen) r->second = {std::min(r->second.first, t.track_id), std::max(r->second.second, t.track_id)};
      rows += t.observations.size();
      merged.tracks.push_back(std::move(t));
    }

    if (!prov.is_null()) {
      // A bootstrap provenance names one sequence; an empty shard has tracks in none.
      const std::string seq = prov.value("sequence", std::string());
      if (seq.empty()) throw std::runtime_error(prov_path + ": no \"sequence\"");
      for (const auto& [s, range] : ids) {
        if (s != seq) throw std::runtime_error(path + ": sequence '" + s + "' but its provenance " + prov_path + " says '" + seq + "'");
      }
      SequenceInfo& info = sequences[seq];
      if (info.first_prov.is_null()) {
        info.first_prov = prov, info.first_source = path;
      } else {
        for (const char* k : {"video", "detector", "beta", "max_vehicles", "alpha", "fps"}) {
          if (info.first_prov.value(k, nlohmann::json()) != prov.value(k, nlohmann::json())) {
            throw std::runtime_error(path + ": sequence '" + seq + "' has " + k + " " + prov.value(k, nlohmann::json()).dump() +
                                     " but " + info.first_source + " has " + info.first_prov.value(k, nlohmann::json()).dump() +
                                     (std::string(k) == "video" ? " (two videos with one file stem: give --sequence)" : ""));
          }
        }
      }
      const nlohmann::json fr = prov.value("frames", nlohmann::json::object());
      Shard sh;
      sh.first = fr.value("first", int64_t{0});
      sh.end = fr.contains("end") && !fr["end"].is_null() ? fr["end"].get<int64_t>() : -1;
      sh.source = path;
      info.shards.push_back(sh);
    } else {
      for (const auto& [s, range] : ids) sequences[s].all_have_provenance = false;
    }

    nlohmann::json src = {{"file", path}, {"rows", rows}, {"provenance", prov.is_null() ? nlohmann::json() : nlohmann::json(prov_path)},
                          {"bootstrap", prov}};
    nlohmann::json seqs = nlohmann::json::object();
    for (const auto& [s, range] : ids) seqs[s] = {{"track_ids", {range.first, range.second}}};
    src["sequences"] = seqs;
    sources.push_back(src);
  }
  for (size_t c = 0; c < kOptionalColumns; ++c) {
    if (column_seen[c] && !column_missing_in[c].empty()) {
      std::fprintf(stderr, "trajcast merge: note: %s has no %s column, so the merged file has none\n",
                   column_missing_in[c].c_str(), column_names[c]);
    }
  }

  std::sort(merged.tracks.begin(), merged.tracks.end(), [](const formats::Track& a, const formats::Track& b) {
    return a.sequence != b.sequence ? a.sequence < b.sequence : a.track_id < b.track_id;
  });
  for (const formats::Track& t : merged.tracks) ++sequences[t.sequence].tracks;

  nlohmann::json per_seq = nlohmann::json::object();
  std::vector<std::string> incomplete;
  for (auto& [seq, info] : sequences) {
    std::sort(info.shards.begin(), info.shards.end(), [](const Shard& a, const Shard& b) { return a.first < b.first; });
    // Tiled: starts at 0, each shard starts where the previous ended, the last is open-ended.
    std::string gap;
    int64_t at = 0;
    for (const Shard& sh : info.shards) {
      if (at < 0) {
        gap = sh.source + " starts at " + std::to_string(sh.first) + " after an open-ended shard";
        break;
      }
      if (sh.first != at) {
        gap = (sh.first > at ? "frames " + std::to_string(at) + ".." + std::to_string(sh.first) + " are in no shard"
                             : sh.source + " overlaps the previous shard");
        break;
      }
      at = sh.end;
    }
    if (gap.empty() && info.shards.empty()) gap = "no provenance";
    if (gap.empty() && at >= 0) gap = "no shard reaches the end of the video (the last ends at " + std::to_string(at) + ")";
    if (gap.empty() && !info.all_have_provenance) gap = "some of its inputs have no provenance";
    nlohmann::json shards = nlohmann::json::array();
    for (const Shard& sh : info.shards) {
      shards.push_back({{"first", sh.first}, {"end", sh.end < 0 ? nlohmann::json() : nlohmann::json(sh.end)}, {"file", sh.source}});
    }
    per_seq[seq] = {{"video", info.first_prov.is_null() ? nlohmann::json() : info.first_prov.value("video", nlohmann::json())},
                    {"detector", info.first_prov.is_null() ? nlohmann::json() : info.first_prov.value("detector", nlohmann::json())},
                    {"tracks", info.tracks},
                    {"shards", shards},
                    {"complete", gap.empty()}};
    if (!gap.empty()) {
      per_seq[seq]["incomplete"] = gap;
      incomplete.push_back(seq + ": " + gap);
    }
  }
  if (o.require_complete && !incomplete.empty()) {
    std::string msg = "merge: --require-complete: ";
    for (size_t i = 0; i < incomplete.size(); ++i) msg += (i ? "; " : "") + incomplete[i];
    throw std::runtime_error(msg);
  }

  formats::WriteTracksCsv(o.out, merged);
  const nlohmann::json p = {{"tool", std::string("trajcast ") + kToolVersion},
                            {"tracks", o.out},
                            {"track_count", merged.tracks.size()},
                            {"sequences", per_seq},
                            {"sources", sources}};
  formats::WriteFileAtomically(prov_out, p.dump(2) + "\n");
  std::printf("merge: %zu inputs, %zu sequences, %zu tracks -> %s (provenance %s)\n", o.inputs.size(), sequences.size(),
              merged.tracks.size(), o.out.c_str(), prov_out.c_str());
  for (const std::string& s : incomplete) std::printf("merge: warning: incomplete %s\n", s.c_str());
}

}  // namespace

void SetupMergeCommand(CLI::App& app) {
  auto opt = std::make_shared<MergeOptions>();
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
  sub->callback([opt] { RunMerge(*opt); });
}

}  // namespace trajcast::cli
