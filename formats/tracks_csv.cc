#include "formats/tracks_csv.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "formats/atomic_file.h"

namespace trajcast::formats {
namespace {

enum Column { kSequence, kTrackId, kFrame, kCx, kCy, kW, kH, kScore, kClass, kFailed, kKlPos, kKlNeg, kNumColumns };
constexpr const char* kColumnNames[kNumColumns] = {"sequence", "track_id", "frame", "cx", "cy", "w", "h",
                                                   "score", "class", "failed", "kl_positive", "kl_negative"};
constexpr int kRequired = 7;

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  return s;
}

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> out;
  size_t start = 0;
  for (;;) {
    const size_t comma = line.find(',', start);
    out.push_back(Trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

[[noreturn]] void Fail(const std::string& name, size_t line, const std::string& what) {
  throw std::runtime_error(name + ":" + std::to_string(line) + ": " + what);
}

int64_t ParseInt(std::string_view s, const std::string& name, size_t line, const char* column) {
  int64_t v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size()) {
    Fail(name, line, std::string("column '") + column + "': '" + std::string(s) + "' is not an integer");
  }
  return v;
}

float ParseFloat(std::string_view s, const std::string& name, size_t line, const char* column) {
  // strtod rather than from_chars<float>: libstdc++ 12 has it, but strtod is locale-proof enough
  // for "C" and accepts exponents the same way.
  std::string tmp(s);
  char* end = nullptr;
  const double v = std::strtod(tmp.c_str(), &end);
  if (tmp.empty() || end != tmp.c_str() + tmp.size()) {
    Fail(name, line, std::string("column '") + column + "': '" + tmp + "' is not a number");
  }
  if (!std::isfinite(v)) Fail(name, line, std::string("column '") + column + "': '" + tmp + "' is not finite");
  // Finite as a double is not enough: values are stored as float (1e300 would become inf).
  if (!std::isfinite(static_cast<float>(v))) {
    Fail(name, line, std::string("column '") + column + "': '" + tmp + "' is out of range");
  }
  return static_cast<float>(v);
}

}  // namespace

TracksFile ParseTracksCsv(const std::string& text, const std::string& name) {
  TracksFile file;
  std::istringstream in(text);
  std::string line_text;
  size_t line = 0;
  int index_of[kNumColumns];
  std::fill(std::begin(index_of), std::end(index_of), -1);
  size_t num_fields = 0;
  bool have_header = false;
  std::map<std::pair<std::string, int64_t>, size_t> track_of;
  std::map<std::pair<std::string, int64_t>, size_t> first_line_of;

  while (std::getline(in, line_text)) {
    ++line;
    const std::string_view trimmed = Trim(line_text);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    const auto fields = SplitFields(trimmed);
    if (!have_header) {
      for (size_t i = 0; i < fields.size(); ++i) {
        int c = 0;
        while (c < kNumColumns && fields[i] != kColumnNames[c]) ++c;
        if (c == kNumColumns) {
          Fail(name, line, "unknown column '" + std::string(fields[i]) +
                               "' (expected sequence,track_id,frame,cx,cy,w,h and optionally "
                               "score,class,failed,kl_positive,kl_negative)");
        }
        if (index_of[c] >= 0) Fail(name, line, "column '" + std::string(fields[i]) + "' appears twice");
        index_of[c] = static_cast<int>(i);
      }
      for (int c = 0; c < kRequired; ++c) {
        if (index_of[c] < 0) Fail(name, line, std::string("header lacks the required column '") + kColumnNames[c] + "'");
      }
      file.has_score = index_of[kScore] >= 0;
      file.has_class = index_of[kClass] >= 0;
      file.has_failed = index_of[kFailed] >= 0;
      file.has_kl = index_of[kKlPos] >= 0 || index_of[kKlNeg] >= 0;
      num_fields = fields.size();
      have_header = true;
      continue;
    }
    if (fields.size() != num_fields) {
      Fail(name, line, "expected " + std::to_string(num_fields) + " fields, found " + std::to_string(fields.size()));
    }
    auto field = [&](Column c) { return fields[static_cast<size_t>(index_of[c])]; };
    const std::string sequence(field(kSequence));
    if (sequence.empty()) Fail(name, line, "column 'sequence' is empty");
    Observation o;
    const int64_t track_id = ParseInt(field(kTrackId), name, line, "track_id");
    o.frame = ParseInt(field(kFrame), name, line, "frame");
    o.cx = ParseFloat(field(kCx), name, line, "cx");
    o.cy = ParseFloat(field(kCy), name, line, "cy");
    o.w = ParseFloat(field(kW), name, line, "w");
    o.h = ParseFloat(field(kH), name, line, "h");
    if (o.w < 0 || o.h < 0) Fail(name, line, "box size must not be negative");
    if (file.has_score) o.score = ParseFloat(field(kScore), name, line, "score");
    std::string cls = file.has_class ? std::string(field(kClass)) : std::string();
    bool failed = false;
    if (file.has_failed) {
      const int64_t f = ParseInt(field(kFailed), name, line, "failed");
      if (f != 0 && f != 1) Fail(name, line, "column 'failed' must be 0 or 1");
      failed = f == 1;
    }
    const float kl_pos = index_of[kKlPos] >= 0 ? ParseFloat(field(kKlPos), name, line, "kl_positive") : 0.0f;
    const float kl_neg = index_of[kKlNeg] >= 0 ? ParseFloat(field(kKlNeg), name, line, "kl_negative") : 0.0f;

    const auto key = std::make_pair(sequence, track_id);
    auto it = track_of.find(key);
    if (it == track_of.end()) {
      it = track_of.emplace(key, file.tracks.size()).first;
      first_line_of[key] = line;
      Track t;
      t.sequence = sequence;
      t.track_id = track_id;
      t.cls = cls;
      t.failed = failed;
      t.kl_positive = kl_pos;
      t.kl_negative = kl_neg;
      file.tracks.push_back(std::move(t));
    } else {
      const Track& t = file.tracks[it->second];
      if (t.cls != cls || t.failed != failed) {
        Fail(name, line, "track " + sequence + "/" + std::to_string(track_id) +
                             " has a different class or failed flag than on line " + std::to_string(first_line_of[key]));
      }
    }
    file.tracks[it->second].observations.push_back(o);
  }
  if (!have_header) throw std::runtime_error(name + ": empty file (no header row)");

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
