#include "firmware_sim/kitti.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>

#include "formats/atomic_file.h"

namespace trajcast::firmware_sim {

namespace {

namespace fs = std::filesystem;

[[noreturn]] void Fail(const std::string& name, size_t line, const std::string& what) {
  throw std::runtime_error(name + ":" + std::to_string(line) + ": " + what);
}

double ParseNumber(const std::string& token, const std::string& name, size_t line, const char* column) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(token.c_str(), &end);
  if (token.empty() || end != token.c_str() + token.size() || errno == ERANGE || !std::isfinite(v)) {
    Fail(name, line, std::string("column ") + column + " is not a finite number: '" + token + "'");
  }
  return v;
}

int64_t ParseInteger(const std::string& token, const std::string& name, size_t line, const char* column) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(token.c_str(), &end, 10);
  if (token.empty() || end != token.c_str() + token.size() || errno == ERANGE) {
    Fail(name, line, std::string("column ") + column + " is not an integer: '" + token + "'");
  }
  return v;
}

const char* VehicleClass(const std::string& type) {
  if (type == "Car") return "car";
  if (type == "Van") return "van";
  if (type == "Truck") return "truck";
  return nullptr;
}

}  // namespace

formats::TracksFile ParseKittiLabels(const std::string& text, const std::string& sequence,
                                     const std::string& name) {
  std::map<int64_t, formats::Track> tracks;
  std::istringstream in(text);
  std::string line;
  size_t line_no = 0;
  std::vector<std::string> cols;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    cols.clear();
    std::istringstream ls(line);
    for (std::string tok; ls >> tok;) cols.push_back(tok);
    if (cols.size() != 17) {
      Fail(name, line_no, "expected 17 space-separated columns, got " + std::to_string(cols.size()));
    }
    const int64_t frame = ParseInteger(cols[0], name, line_no, "frame");
    const int64_t track_id = ParseInteger(cols[1], name, line_no, "track_id");
    if (frame < 0) Fail(name, line_no, "negative frame " + cols[0]);
    const char* cls = VehicleClass(cols[2]);
    const double left = ParseNumber(cols[6], name, line_no, "left");
    const double top = ParseNumber(cols[7], name, line_no, "top");
    const double right = ParseNumber(cols[8], name, line_no, "right");
    const double bottom = ParseNumber(cols[9], name, line_no, "bottom");
    if (cls == nullptr || track_id < 0) continue;
    if (right < left || bottom < top) Fail(name, line_no, "box with right < left or bottom < top");
    formats::Track& t = tracks[track_id];
    if (t.observations.empty()) {
      t.sequence = sequence;
      t.track_id = track_id;
      t.cls = cls;
    }
    formats::Observation o;
    o.frame = frame;
    o.cx = static_cast<float>((left + right) / 2);
    o.cy = static_cast<float>((top + bottom) / 2);
    o.w = static_cast<float>(right - left);
    o.h = static_cast<float>(bottom - top);
    t.observations.push_back(o);
  }
  formats::TracksFile file;
  file.has_class = true;
  for (auto& [id, t] : tracks) {
    std::sort(t.observations.begin(), t.observations.end(),
              [](const formats::Observation& a, const formats::Observation& b) { return a.frame < b.frame; });
    for (size_t i = 1; i < t.observations.size(); ++i) {
      if (t.observations[i].frame == t.observations[i - 1].frame) {
        throw std::runtime_error(name + ": track " + std::to_string(id) + " has frame " +
                                 std::to_string(t.observations[i].frame) + " twice");
      }
    }
    file.tracks.push_back(std::move(t));
  }
  return file;
}

formats::TracksFile ReadKittiLabels(const std::string& path) {
  std::vector<fs::path> files;
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    for (const fs::directory_entry& e : fs::directory_iterator(path, ec)) {
      if (e.is_regular_file() && e.path().extension() == ".txt") files.push_back(e.path());
    }
    if (ec) throw std::runtime_error(path + ": cannot list the directory: " + ec.message());
    std::sort(files.begin(), files.end());
    if (files.empty()) throw std::runtime_error(path + ": no KITTI label file (*.txt) in this directory");
  } else {
    files.push_back(path);
  }
  formats::TracksFile all;
  all.has_class = true;
  for (const fs::path& p : files) {
    const std::vector<uint8_t> bytes = formats::ReadFileBytes(p.string());
    formats::TracksFile one = ParseKittiLabels(std::string(bytes.begin(), bytes.end()), p.stem().string(), p.string());
    for (formats::Track& t : one.tracks) all.tracks.push_back(std::move(t));
  }
  return all;
}

}  // namespace trajcast::firmware_sim
