#include "formats/kitti_labels.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace trajcast::formats {
namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

[[noreturn]] void Fail(const std::string& name, size_t line, const std::string& what) {
  throw std::runtime_error(name + ":" + std::to_string(line) + ": " + what);
}

double Number(const std::string& s, const std::string& name, size_t line, const char* column) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v)) {
    Fail(name, line, std::string("column '") + column + "': '" + s + "' is not a finite number");
  }
  return v;
}

int64_t Integer(const std::string& s, const std::string& name, size_t line, const char* column) {
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size()) {
    Fail(name, line, std::string("column '") + column + "': '" + s + "' is not an integer");
  }
  return v;
}

}  // namespace

std::vector<std::string> DefaultKittiClasses() { return {"Car", "Van", "Truck"}; }

void ParseKittiLabels(const std::string& text, const std::string& sequence, const std::string& name,
                      const std::vector<std::string>& classes, formats::TracksFile* out) {
  std::vector<std::string> wanted;
  for (const auto& c : classes) wanted.push_back(Lower(c));
  std::map<int64_t, size_t> track_of;  // track_id -> index into out->tracks (this sequence)
  std::map<std::pair<int64_t, int64_t>, size_t> line_of;  // (track, frame) -> first line
  std::istringstream in(text);
  std::string line_text;
  size_t line = 0;
  const size_t first_new = out->tracks.size();
  while (std::getline(in, line_text)) {
    ++line;
    if (!line_text.empty() && line_text.back() == '\r') line_text.pop_back();
    if (line_text.find_first_not_of(" \t") == std::string::npos) continue;
    std::istringstream fields(line_text);
    std::vector<std::string> f;
    for (std::string tok; fields >> tok;) f.push_back(tok);
    if (f.size() != 17) {
      Fail(name, line, "expected 17 space-separated columns, got " + std::to_string(f.size()));
    }
    const int64_t frame = Integer(f[0], name, line, "frame");
    const int64_t track_id = Integer(f[1], name, line, "track_id");
    const std::string type = Lower(f[2]);
    if (frame < 0) Fail(name, line, "negative frame " + f[0]);
    if (track_id < 0) continue;  // DontCare
    if (std::find(wanted.begin(), wanted.end(), type) == wanted.end()) continue;
    const double left = Number(f[6], name, line, "left"), top = Number(f[7], name, line, "top");
    const double right = Number(f[8], name, line, "right"), bottom = Number(f[9], name, line, "bottom");
    if (right < left || bottom < top) Fail(name, line, "box has right < left or bottom < top");
    auto it = track_of.find(track_id);
    if (it == track_of.end()) {
      formats::Track t;
      t.sequence = sequence;
      t.track_id = track_id;
      t.cls = type;
      out->tracks.push_back(std::move(t));
      it = track_of.emplace(track_id, out->tracks.size() - 1).first;
    }
    formats::Track& track = out->tracks[it->second];
    if (track.cls != type) {
      Fail(name, line, "track " + f[1] + " changes type from " + track.cls + " to " + type);
    }
    const auto [dup, inserted] = line_of.emplace(std::make_pair(track_id, frame), line);
    if (!inserted) {
      Fail(name, line, "track " + f[1] + " has frame " + f[0] + " twice (first on line " +
                           std::to_string(dup->second) + ")");
    }
    formats::Observation o;
    o.frame = frame;
    o.cx = static_cast<float>((left + right) / 2);
    o.cy = static_cast<float>((top + bottom) / 2);
    o.w = static_cast<float>(right - left);
    o.h = static_cast<float>(bottom - top);
    // Finite doubles can still leave float's range (or overflow in the sums above).
    if (!std::isfinite(o.cx) || !std::isfinite(o.cy) || !std::isfinite(o.w) || !std::isfinite(o.h)) {
      Fail(name, line, "box coordinates out of range");
    }
    track.observations.push_back(o);
  }
  for (size_t i = first_new; i < out->tracks.size(); ++i) {
    auto& obs = out->tracks[i].observations;
    std::sort(obs.begin(), obs.end(), [](const auto& a, const auto& b) { return a.frame < b.frame; });
  }
  std::sort(out->tracks.begin() + static_cast<std::ptrdiff_t>(first_new), out->tracks.end(),
            [](const auto& a, const auto& b) { return a.track_id < b.track_id; });
  out->has_class = true;
}

formats::TracksFile ImportKittiDirectory(const std::string& dir, const std::vector<std::string>& classes) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw std::runtime_error(dir + ": not a directory");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().extension() == ".txt") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw std::runtime_error(dir + ": no KITTI label files (NNNN.txt)");
  formats::TracksFile out;
  for (const auto& p : files) {
    std::ifstream in(p, std::ios::binary);
    if (!in) throw std::runtime_error(p.string() + ": cannot open");
    std::stringstream ss;
    ss << in.rdbuf();
    ParseKittiLabels(ss.str(), p.stem().string(), p.string(), classes, &out);
  }
  std::sort(out.tracks.begin(), out.tracks.end(), [](const auto& a, const auto& b) {
    return a.sequence != b.sequence ? a.sequence < b.sequence : a.track_id < b.track_id;
  });
  out.has_class = true;
  return out;
}

formats::TracksFile ReadKittiLabels(const std::string& path, const std::vector<std::string>& classes) {
  namespace fs = std::filesystem;
  if (fs::is_directory(path)) return ImportKittiDirectory(path, classes);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  formats::TracksFile out;
  ParseKittiLabels(ss.str(), fs::path(path).stem().string(), path, classes, &out);
  return out;
}

}  // namespace trajcast::formats
