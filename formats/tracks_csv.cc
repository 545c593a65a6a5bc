#include "formats/tracks_csv.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "formats/atomic_file.h"
#include "formats/csv.h"

namespace trajcast::formats {
namespace {

enum Column { kSequence, kTrackId, kFrame, kCx, kCy, kW, kH, kScore, kClass, kFailed, kKlPos, kKlNeg, kLost, kNumColumns };
constexpr const char* kColumnNames[kNumColumns] = {"sequence", "track_id", "frame", "cx", "cy", "w", "h",
                                                   "score", "class", "failed", "kl_positive", "kl_negative", "lost"};
constexpr int kRequired = 7;
// Pixel coordinates and box sizes beyond a million pixels are no camera's; such a value is a
// corrupt or unit-confused file (metres in 1e-6, a missing decimal point), and refusing it here
// keeps it from poisoning normalisation statistics and error figures downstream.
constexpr float kMaxPixels = 1e6f;

// One row's observation (frame, box, score), checked: box size not negative, every coordinate
// within +-kMaxPixels.
Observation ReadObservation(const CsvReader& csv) {
  Observation o;
  o.frame = csv.Int(kFrame);
  o.cx = csv.Float(kCx);
  o.cy = csv.Float(kCy);
  o.w = csv.Float(kW);
  o.h = csv.Float(kH);
  if (o.w < 0 || o.h < 0) csv.Fail("box size must not be negative");
  for (const Column c : {kCx, kCy, kW, kH}) {
    const float v = c == kCx ? o.cx : c == kCy ? o.cy : c == kW ? o.w : o.h;
    if (std::fabs(v) > kMaxPixels) {
      csv.Fail(std::string("column '") + kColumnNames[c] + "': '" + std::string(csv.Field(c)) +
               "' is beyond +-1e6 pixels (not an image coordinate)");
    }
  }
  if (csv.Has(kScore)) o.score = csv.Float(kScore);
  return o;
}

// The columns that belong to a whole track (the same on each of its rows), as one row gives them.
struct TrackFields {
  std::string cls;
  bool failed = false, lost = false;
  float kl_pos = 0, kl_neg = 0;
};

bool ReadFlag(const CsvReader& csv, Column c) {
  const int64_t v = csv.Int(c);
  if (v != 0 && v != 1) csv.Fail(std::string("column '") + kColumnNames[c] + "' must be 0 or 1");
  return v == 1;
}

TrackFields ReadTrackFields(const CsvReader& csv) {
  TrackFields t;
  if (csv.Has(kClass)) t.cls = std::string(csv.Field(kClass));
  if (csv.Has(kFailed)) t.failed = ReadFlag(csv, kFailed);
  if (csv.Has(kLost)) t.lost = ReadFlag(csv, kLost);
  t.kl_pos = csv.Has(kKlPos) ? csv.Float(kKlPos) : 0.0f;
  t.kl_neg = csv.Has(kKlNeg) ? csv.Float(kKlNeg) : 0.0f;
  return t;
}

// Each track's observations in frame order (a frame twice is an error naming the file), and the
// tracks in (sequence, track_id) order.
void SortTracks(TracksFile& file, const std::string& name) {
  for (Track& t : file.tracks) {
    auto& obs = t.observations;
    std::stable_sort(obs.begin(), obs.end(), [](const Observation& a, const Observation& b) { return a.frame < b.frame; });
    for (size_t i = 1; i < obs.size(); ++i) {
      if (obs[i].frame == obs[i - 1].frame) {
        throw std::runtime_error(name + ": track " + t.sequence + "/" + std::to_string(t.track_id) +
                                 " has frame " + std::to_string(obs[i].frame) + " twice");
      }
    }
  }
  std::sort(file.tracks.begin(), file.tracks.end(), [](const Track& a, const Track& b) {
    return a.sequence != b.sequence ? a.sequence < b.sequence : a.track_id < b.track_id;
  });
}

}  // namespace

TracksFile ParseTracksCsv(const std::string& text, const std::string& name) {
  TracksFile file;
  CsvReader csv(text, name, {std::begin(kColumnNames), std::end(kColumnNames)}, kRequired);
  std::map<std::pair<std::string, int64_t>, size_t> track_of;
  std::map<std::pair<std::string, int64_t>, size_t> first_line_of;
  while (csv.Next()) {
    const size_t line = csv.line();
    const std::string sequence(csv.Field(kSequence));
    if (sequence.empty()) csv.Fail("column 'sequence' is empty");
    const int64_t track_id = csv.Int(kTrackId);
    const Observation o = ReadObservation(csv);
    TrackFields fields = ReadTrackFields(csv);

    const auto key = std::make_pair(sequence, track_id);
    auto it = track_of.find(key);
    if (it == track_of.end()) {
      it = track_of.emplace(key, file.tracks.size()).first;
      first_line_of[key] = line;
      Track t;
      t.sequence = sequence;
      t.track_id = track_id;
      t.cls = std::move(fields.cls);
      t.failed = fields.failed;
      t.lost = fields.lost;
      t.kl_positive = fields.kl_pos;
      t.kl_negative = fields.kl_neg;
      file.tracks.push_back(std::move(t));
    } else {
      const Track& t = file.tracks[it->second];
      if (t.cls != fields.cls || t.failed != fields.failed || t.lost != fields.lost) {
        csv.Fail("track " + sequence + "/" + std::to_string(track_id) +
                 " has a different class, failed or lost flag than on line " + std::to_string(first_line_of[key]));
      }
    }
    file.tracks[it->second].observations.push_back(o);
  }
  file.has_score = csv.Has(kScore);  // the header has been read, even when no row followed
  file.has_class = csv.Has(kClass);
  file.has_failed = csv.Has(kFailed);
  file.has_kl = csv.Has(kKlPos) || csv.Has(kKlNeg);
  file.has_lost = csv.Has(kLost);
  SortTracks(file, name);
  return file;
}

TracksFile ReadTracksCsv(const std::string& path) {
  const std::vector<uint8_t> bytes = ReadFileBytes(path);
  return ParseTracksCsv(std::string(bytes.begin(), bytes.end()), path);
}

std::string FormatTracksCsv(const TracksFile& file) {
  std::string out = "sequence,track_id,frame,cx,cy,w,h";
  if (file.has_score) out += ",score";
  if (file.has_class) out += ",class";
  if (file.has_failed) out += ",failed";
  if (file.has_kl) out += ",kl_positive,kl_negative";
  if (file.has_lost) out += ",lost";
  out += "\n";
  char buf[256];
  for (const Track& t : file.tracks) {
    // A comma or line break would split the row; a sequence starting with '#' (legal in a file
    // whose first column is another) would turn the written row into a comment: lost on re-read.
    if (t.sequence.find_first_of(",\r\n") != std::string::npos || t.cls.find_first_of(",\r\n") != std::string::npos ||
        (!t.sequence.empty() && t.sequence.front() == '#')) {
      throw std::runtime_error("track " + t.sequence + "/" + std::to_string(t.track_id) +
                               ": sequence and class must not contain commas or line breaks, and a sequence "
                               "must not start with '#'");
    }
    for (const Observation& o : t.observations) {
      std::snprintf(buf, sizeof buf, "%lld,%lld,%.3f,%.3f,%.3f,%.3f", static_cast<long long>(t.track_id),
                    static_cast<long long>(o.frame), o.cx, o.cy, o.w, o.h);
      out += t.sequence;
      out += ",";
      out += buf;
      if (file.has_score) {
        std::snprintf(buf, sizeof buf, ",%.4f", o.score);
        out += buf;
      }
      if (file.has_class) out += "," + t.cls;
      if (file.has_failed) out += t.failed ? ",1" : ",0";
      if (file.has_kl) {
        std::snprintf(buf, sizeof buf, ",%.6g,%.6g", t.kl_positive, t.kl_negative);
        out += buf;
      }
      if (file.has_lost) out += t.lost ? ",1" : ",0";
      out += "\n";
    }
  }
  return out;
}

void WriteTracksCsv(const std::string& path, const TracksFile& file) {
  WriteFileAtomically(path, FormatTracksCsv(file));
}

std::vector<Run> SplitIntoRuns(const TracksFile& file, size_t min_length) {
  std::vector<Run> runs;
  for (size_t ti = 0; ti < file.tracks.size(); ++ti) {
    const auto& obs = file.tracks[ti].observations;
    size_t start = 0;
    for (size_t i = 1; i <= obs.size(); ++i) {
      if (i == obs.size() || obs[i].frame != obs[i - 1].frame + 1) {
        if (i - start >= min_length && i > start) runs.push_back(Run{ti, start, i - start});
        start = i;
      }
    }
  }
  return runs;
}

}  // namespace trajcast::formats
