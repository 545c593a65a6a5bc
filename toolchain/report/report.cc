#include "toolchain/report/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "formats/atomic_file.h"
#include "formats/tracks_csv.h"
#include "toolchain/report/util.h"
#include "host/version.h"
#if __has_include("host/plot/plot.h")
#include "host/plot/plot.h"
#else
#include "host/plot/plot.h"
#endif

namespace trajcast::report {
namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

// ---------------------------------------------------------------- the paper's printed numbers
// PAPER.md / paper.tex, Tables 1 and 2 (test MSE, px^2). Its "independent CNN" is the SUM of its five
// block MSEs; their mean is 3,036.3.
struct PaperRow {
  const char* key;
  const char* label;
  const char* mse;  // as printed in the paper; nullptr: not in the paper
};
const std::vector<PaperRow>& MethodRows() {
  static const std::vector<PaperRow> rows = {
      {"decision_tree", "Decision tree", "39516.815"},
      {"last_value", "Last value", "23511.61"},
      {"linear_regression", "Linear regression", "19600.36"},
      {"mean", "Mean", "7259.255"},
      {"cnn_independent", "Independent CNN (mean of its blocks)", "3036.31 (its 5 blocks' mean)"},
      {"cnn_independent_sum", "Independent CNN, sum of its 5 blocks (what the paper printed)", "15181.55"},
      {"cnn_joint", "Joint CNN", "3393.64"},
      {"cnn_iterative", "Iterative CNN (paper: not trained)", nullptr},
      {"constant_velocity", "Constant velocity (not in the paper)", nullptr},
      {"constant_acceleration", "Constant acceleration (not in the paper)", nullptr},
      {"kalman", "Kalman filter, CV (not in the paper)", nullptr}};
  return rows;
}
const double kPaperBlocks[5] = {558.28, 1574.35, 2684.40, 4172.05, 6192.45};
const char* const kPaperBlockText[5] = {"558.28", "1574.35", "2684.40", "4172.05", "6192.45"};

// ---------------------------------------------------------------- document model
struct Table {
  std::vector<std::string> head;
  std::vector<std::vector<std::string>> rows;
};
struct Block {
  enum class Kind { kText, kTable, kFigure, kPre, kNotRun };
  Kind kind = Kind::kText;
  std::string text;     // text, pre, not-run reason, or figure caption
  Table table;
  std::string png;      // figure bytes
  std::string md_ref;   // figure: path for the Markdown file (relative to it)
};
struct Section {
  std::string id, title;
  std::vector<Block> blocks;
  void Text(std::string t) { blocks.push_back({Block::Kind::kText, std::move(t), {}, {}, {}}); }
  void Pre(std::string t) { blocks.push_back({Block::Kind::kPre, std::move(t), {}, {}, {}}); }
  void NotRun(std::string t) { blocks.push_back({Block::Kind::kNotRun, std::move(t), {}, {}, {}}); }
  void Add(Table t, std::string caption = "") {
    if (!caption.empty()) Text(std::move(caption));
    Block b;
    b.kind = Block::Kind::kTable;
    b.table = std::move(t);
    blocks.push_back(std::move(b));
  }
};

// ---------------------------------------------------------------- inputs
struct TrainRun {
  fs::path dir;
  Json report, run;  // run: empty object when run.json is missing
  std::string label;
};
struct JsonFile {
  fs::path path;
  Json j;
};
struct ReviewDir {
  fs::path dir;
  std::vector<fs::path> sheets, strips;
};
struct TracksInfo {
  fs::path path;
  std::string sha256;
  size_t tracks = 0, observations = 0, flagged = 0, sequences = 0, full = 0;
  int64_t frames_spanned = 0;  // sum over sequences of (last - first + 1)
  formats::TracksFile file;
};
struct Inputs {
  std::vector<TrainRun> train;
  std::vector<JsonFile> sims, scores, review_stats, scenes;
  std::map<fs::path, ReviewDir> reviews;
  std::vector<TracksInfo> tracks;
  std::vector<fs::path> models, inspect_texts, command_logs;
  std::vector<std::string> used;  // every file read, for the inputs list
};

Json ReadJsonFile(const fs::path& p) {
  try {
    return Json::parse(ReadFileText(p.string()));
  } catch (const Json::exception& e) {
    throw std::runtime_error(p.string() + ": not valid JSON (" + e.what() + ")");
  }
}

bool Has(const Json& j, const char* k) { return j.is_object() && j.contains(k); }

void Classify(const fs::path& p, Inputs* in, std::set<fs::path>* seen) {
  std::error_code ec;
  const fs::path canon = fs::weakly_canonical(p, ec);
  if (!seen->insert(ec ? p : canon).second) return;
  const std::string name = p.filename().string();
  const std::string ext = p.extension().string();
  static const std::regex strip_re(R"(^(.*)_w(\d+)_t(\d+)\.png$)"), sheet_re(R"(^(.*)_w(\d+)\.png$)");
  if (ext == ".json") {
    if (fs::file_size(p, ec) > (64u << 20)) return;
    Json j;
    try {
      j = Json::parse(ReadFileText(p.string()));
    } catch (const Json::exception&) {
      return;  // not ours
    }
    if (!j.is_object()) return;
    if (name == "report.json" && j.value("format", std::string()) == "trajcast-report") {
      TrainRun r;
      r.dir = p.parent_path();
      r.report = std::move(j);
      const fs::path run = r.dir / "run.json";
      r.run = fs::exists(run) ? ReadJsonFile(run) : Json::object();
      in->train.push_back(std::move(r));
    } else if (Has(j, "latency_us") && Has(j, "heap_allocations_after_init")) {
      in->sims.push_back({p, std::move(j)});
    } else if (Has(j, "failure_test") && Has(j, "mean_centre_error_px")) {
      in->scores.push_back({p, std::move(j)});
    } else if (Has(j, "kept") && Has(j, "dropped") && Has(j, "undecided_rule")) {
      in->review_stats.push_back({p, std::move(j)});
    } else if (name == "scene.json") {
      in->scenes.push_back({p, std::move(j)});
    } else {
      return;
    }
    in->used.push_back(p.string());
  } else if (ext == ".png") {
    std::smatch m;
    if (std::regex_match(name, m, strip_re)) {
      auto& d = in->reviews[p.parent_path()];
      d.dir = p.parent_path();
      d.strips.push_back(p);
    } else if (std::regex_match(name, m, sheet_re)) {
      auto& d = in->reviews[p.parent_path()];
      d.dir = p.parent_path();
      d.sheets.push_back(p);
    }
  } else if (ext == ".csv") {
    if ((name == "truth.csv" || name == "boxes.csv") && fs::exists(p.parent_path() / "scene.json")) return;
    std::string head;
    {
      FILE* f = std::fopen(p.c_str(), "rb");
      if (!f) return;
      char buf[256];
      const size_t n = std::fread(buf, 1, sizeof buf, f);
      std::fclose(f);
      head.assign(buf, n);
    }
    if (head.rfind("sequence,track_id,frame", 0) != 0) return;
    TracksInfo t;
    t.path = p;
    const std::string text = ReadFileText(p.string());
    t.sha256 = Sha256Hex(text);
    t.file = formats::ParseTracksCsv(text, p.string());
    std::map<std::string, std::pair<int64_t, int64_t>> span;
    for (const auto& tr : t.file.tracks) {
      ++t.tracks;
      t.observations += tr.observations.size();
      t.flagged += tr.failed ? 1 : 0;
      if (tr.observations.size() >= 50) ++t.full;
      if (tr.observations.empty()) continue;
      auto it = span.find(tr.sequence);
      const int64_t a = tr.observations.front().frame, b = tr.observations.back().frame;
      if (it == span.end()) {
        span[tr.sequence] = {a, b};
      } else {
        it->second.first = std::min(it->second.first, a);
        it->second.second = std::max(it->second.second, b);
      }
    }
    t.sequences = span.size();
    for (const auto& [s, ab] : span) t.frames_spanned += ab.second - ab.first + 1;
    in->tracks.push_back(std::move(t));
    in->used.push_back(p.string());
  } else if (ext == ".tcm") {
    in->models.push_back(p);
  } else if (ext == ".txt" && name.find("inspect") != std::string::npos) {
    in->inspect_texts.push_back(p);
    in->used.push_back(p.string());
  } else if (name == "commands.tsv") {
    in->command_logs.push_back(p);
    in->used.push_back(p.string());
  }
}

Inputs Discover(const std::vector<std::string>& paths) {
  Inputs in;
  std::set<fs::path> seen;
  for (const auto& a : paths) {
    const fs::path p(a);
    if (!fs::exists(p)) throw std::runtime_error(a + ": no such file or directory");
    if (fs::is_regular_file(p)) {
      Classify(p, &in, &seen);
      continue;
    }
    std::vector<fs::path> files;
    for (auto it = fs::recursive_directory_iterator(p, fs::directory_options::skip_permission_denied);
         it != fs::recursive_directory_iterator(); ++it) {
      const std::string n = it->path().filename().string();
      if (it->is_directory() && (n == "node_modules" || n == ".git" || (n.size() > 5 && n.substr(n.size() - 5) == ".ckpt"))) {
        it.disable_recursion_pending();
        continue;
      }
      if (it->is_regular_file()) files.push_back(it->path());
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) Classify(f, &in, &seen);
  }
  for (auto& [d, r] : in.reviews) {
    std::sort(r.sheets.begin(), r.sheets.end());
    std::sort(r.strips.begin(), r.strips.end());
  }
  std::sort(in.train.begin(), in.train.end(), [](const TrainRun& a, const TrainRun& b) { return a.dir < b.dir; });
  return in;
}

// ---------------------------------------------------------------- formatting
std::string Fmt(double v, int prec) {
  if (!std::isfinite(v)) return "—";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}
// Microseconds as "12.3 µs" below a millisecond, "4.56 ms" above.
std::string Duration(double us) {
  if (!std::isfinite(us)) return "—";
  return us < 1000 ? Fmt(us, 1) + " \u00b5s" : Fmt(us / 1000, 2) + " ms";
}
std::string Int(long long v) {
  std::string s = std::to_string(v < 0 ? -v : v), out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (i && (s.size() - i) % 3 == 0) out += ',';
    out += s[i];
  }
  return (v < 0 ? "-" : "") + out;
}
const Json* At(const Json& j, std::initializer_list<const char*> path) {
  const Json* p = &j;
  for (const char* k : path) {
    if (!p->is_object() || !p->contains(k)) return nullptr;
    p = &(*p)[k];
  }
  return p;
}
std::string Num(const Json& j, std::initializer_list<const char*> path, int prec, const char* missing = "—") {
  const Json* v = At(j, path);
  if (!v || !v->is_number()) return missing;
  if (v->is_number_integer() || v->is_number_unsigned()) return Int(v->get<long long>());
  return Fmt(v->get<double>(), prec);
}
std::optional<double> Dbl(const Json& j, std::initializer_list<const char*> path) {
  const Json* v = At(j, path);
  if (!v || !v->is_number()) return std::nullopt;
  return v->get<double>();
}
std::string Str(const Json& j, std::initializer_list<const char*> path, const char* missing = "—") {
  const Json* v = At(j, path);
  if (!v) return missing;
  if (v->is_string()) return v->get<std::string>();
  return v->dump();
}
// A JSON value as one short cell: scalars as they are, arrays/objects compacted.
std::string Cell(const Json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) {
    const double d = v.get<double>();
    return Fmt(d, std::fabs(d) >= 100 ? 1 : std::fabs(d) >= 1 ? 3 : 5);
  }
  if (v.is_null()) return "null";
  std::string s = v.dump();
  if (s.size() > 160) s = s.substr(0, 157) + "...";
  return s;
}

std::string Rel(const fs::path& p, const fs::path& base) {
  std::error_code ec;
  const fs::path r = fs::relative(p, base, ec);
  return ec || r.empty() ? p.string() : r.string();
}

std::string Png(const plot::Image& img) {
  const std::vector<uint8_t> b = plot::EncodePng(img);
  return std::string(reinterpret_cast<const char*>(b.data()), b.size());
}

// ---------------------------------------------------------------- the builder
class Builder {
 public:
  Builder(const ReportOptions& o, Inputs in) : o_(o), in_(std::move(in)) {
    html_dir_ = fs::absolute(o.out_html).parent_path();
    md_dir_ = fs::absolute(o.out_md).parent_path();
    files_dir_ = md_dir_ / (fs::path(o.out_md).stem().string() + "_files");
    for (auto& r : in_.train) r.label = RunLabel(r);
  }

  std::vector<Section> Build() {
    std::vector<Section> s;
    s.push_back(Glance());
    s.push_back(WhatRan());
    s.push_back(DataTable());
    s.push_back(Table1());
    s.push_back(Table2());
    s.push_back(CrossValidation());
    s.push_back(Fig1());
    s.push_back(Fig2());
    s.push_back(Fig3());
    s.push_back(Fig45());
    s.push_back(Horizon());
    s.push_back(FailureTest());
    s.push_back(Runtime());
    s.push_back(Export());
    s.push_back(InputsList());
    return s;
  }

  ReportSummary summary;
  std::vector<std::pair<fs::path, std::string>> generated;  // Markdown copies of generated figures

 private:
  std::string RunLabel(const TrainRun& r) const {
    std::string l = Rel(r.dir, html_dir_);
    const std::string split = Str(r.report, {"settings", "split"}, "");
    const std::string tracks = fs::path(Str(r.report, {"tracks", "path"}, "")).filename().string();
    if (!tracks.empty() || !split.empty()) l += " (" + tracks + (split.empty() ? "" : ", " + split + " split") + ")";
    return l;
  }

  void NotRun(Section* s, const std::string& why) {
    s->NotRun(why);
    summary.not_run.push_back(s->title);
  }

  // A figure from an existing PNG file.
  void FileFigure(Section* s, const fs::path& p, const std::string& caption) {
    Block b;
    b.kind = Block::Kind::kFigure;
    b.png = ReadFileText(p.string());
    b.text = caption + " [" + Rel(p, html_dir_) + "]";
    b.md_ref = Rel(p, md_dir_);
    s->blocks.push_back(std::move(b));
    in_.used.push_back(p.string());
    ++summary.figures;
  }
  // A figure rendered here.
  void GenFigure(Section* s, const std::string& file, std::string png, const std::string& caption) {
    Block b;
    b.kind = Block::Kind::kFigure;
    b.text = caption + " (drawn by trajcast report)";
    b.md_ref = Rel(files_dir_ / file, md_dir_);
    generated.emplace_back(files_dir_ / file, png);
    b.png = std::move(png);
    s->blocks.push_back(std::move(b));
    ++summary.figures;
  }

  // ---- sections
  Section Glance() {
    Section s{"glance", "At a glance", {}};
    std::vector<std::string> lines;
    for (const auto& r : in_.train) {
      const Json& m = r.report.value("methods", Json::object());
      const std::string best = r.report.value("best_method", std::string());
      std::string line = "Run " + r.label + ": " + Num(r.report, {"counts", "test"}, 0) + " test windows; best by MSE: " +
                         best + " (" + Num(m, {best.c_str(), "mse"}, 1) + " px^2, ADE " + Num(m, {best.c_str(), "ade"}, 1) + " px)";
      if (m.contains("cnn_joint")) line += "; joint CNN " + Num(m, {"cnn_joint", "mse"}, 1) + " px^2 (paper 3393.64)";
      if (m.contains("constant_velocity")) line += "; constant velocity " + Num(m, {"constant_velocity", "mse"}, 1);
      lines.push_back(line + ".");
    }
    long long tp = 0, fp = 0, fn = 0, tn = 0;
    for (const auto& sc : in_.scores) {
      tp += sc.j["failure_test"].value("tp", 0LL);
      fp += sc.j["failure_test"].value("fp", 0LL);
      fn += sc.j["failure_test"].value("fn", 0LL);
      tn += sc.j["failure_test"].value("tn", 0LL);
    }
    if (!in_.scores.empty()) {
      lines.push_back("Failure test against synthetic truth over " + std::to_string(in_.scores.size()) +
                      " scene(s): tp " + Int(tp) + ", fp " + Int(fp) + ", fn " + Int(fn) + ", tn " + Int(tn) +
                      "; precision " + (tp + fp ? Fmt(double(tp) / double(tp + fp), 2) : std::string("undefined")) +
                      ", recall " + (tp + fn ? Fmt(double(tp) / double(tp + fn), 2) : std::string("undefined")) + ".");
    }
    for (const auto& sim : in_.sims) {
      lines.push_back("Runtime replay " + Rel(sim.path, html_dir_) + ": " + Num(sim.j, {"frames"}, 0) + " frames, " +
                      Num(sim.j, {"forecasts"}, 0) + " forecasts (" + Num(sim.j, {"degraded_forecasts"}, 0) +
                      " degraded), latency median " + Duration(Dbl(sim.j, {"latency_us", "median"}).value_or(NAN)) +
                      ", p99 " + Duration(Dbl(sim.j, {"latency_us", "p99"}).value_or(NAN)) + ", " +
                      Num(sim.j, {"deadline_misses"}, 0) + " deadline misses, " +
                      Num(sim.j, {"heap_allocations_after_init"}, 0) + " heap allocations after Init.");
    }
    if (lines.empty()) NotRun(&s, "no training run, bootstrap score or runtime replay found in the inputs");
    for (auto& l : lines) s.Text(l);
    return s;
  }

  Section WhatRan() {
    Section s{"ran", "What ran: commands, settings, versions, data hashes", {}};
    for (const auto& p : in_.command_logs) {
      Table t{{"#", "command", "seconds", "exit"}, {}};
      std::istringstream lines(ReadFileText(p.string()));
      std::string line;
      int n = 0;
      while (std::getline(lines, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::vector<std::string> f;
        std::string cell;
        std::istringstream ls(line);
        while (std::getline(ls, cell, '\t')) f.push_back(cell);
        f.resize(3);
        t.rows.push_back({std::to_string(++n), f[0], f[1], f[2]});
      }
      s.Add(std::move(t), "Commands, in order (" + Rel(p, html_dir_) + "):");
    }
    if (in_.command_logs.empty()) s.Text("No command log (commands.tsv, written by scripts/demo) among the inputs.");
    Table v{{"artefact", "tool version", "created (UTC)", "data SHA-256"}, {}};
    for (const auto& r : in_.train) {
      v.rows.push_back({"training run " + r.label, Str(r.report, {"tool_version"}), Str(r.report, {"created_utc"}),
                        Str(r.report, {"tracks", "sha256"})});
    }
    for (const auto& t : in_.tracks) v.rows.push_back({"tracks " + Rel(t.path, html_dir_), "", "", t.sha256});
    for (const auto& m : in_.models) {
      v.rows.push_back({"model " + Rel(m, html_dir_) + " (" + Int(static_cast<long long>(fs::file_size(m))) + " bytes)", "", "",
                        Sha256Hex(ReadFileText(m.string()))});
    }
    for (const auto& sim : in_.sims) {
      v.rows.push_back({"firmware_sim " + Rel(sim.path, html_dir_), Str(sim.j, {"model", "tool_version"}, ""),
                        Str(sim.j, {"model", "created_utc"}, ""), ""});
    }
    v.rows.push_back({"this report", std::string("trajcast ") + kToolVersion + ", compiler " + __VERSION__, UtcNow(), ""});
    s.Add(std::move(v), "Versions and data hashes:");
    for (const auto& r : in_.train) {
      Table t{{"setting", "value"}, {}};
      const Json* st = At(r.report, {"settings"});
      if (st && st->is_object()) {
        for (auto it = st->begin(); it != st->end(); ++it) t.rows.push_back({it.key(), Cell(it.value())});
      }
      s.Add(std::move(t), "Training settings of " + r.label + ":");
    }
    if (!in_.scenes.empty()) {
      Table t{{"scene", "settings"}, {}};
      for (const auto& sc : in_.scenes) {
        std::string d;
        for (const char* k : {"seed", "frames", "fps", "width", "height", "vehicles"}) {
          const Json* x = At(sc.j, {k});
          if (x) d += std::string(d.empty() ? "" : ", ") + k + " " + Cell(x->is_array() ? Json(x->size()) : *x);
        }
        t.rows.push_back({Rel(sc.path.parent_path(), html_dir_), d});
      }
      s.Add(std::move(t), "Synthetic scenes (trajcast synth):");
    }
    return s;
  }

  // The paper's data against ours.
  Section DataTable() {
    Section s{"data", "Data (the paper's data counts beside ours)", {}};
    if (in_.tracks.empty() && in_.train.empty()) {
      NotRun(&s, "no tracks CSV or training run among the inputs");
      return s;
    }
    if (!in_.tracks.empty()) {
      Table t{{"tracks file", "sequences", "frames spanned", "tracks", ">= 50 steps", "observations", "flagged failed"}, {}};
      for (const auto& f : in_.tracks) {
        t.rows.push_back({Rel(f.path, html_dir_), Int(long(f.sequences)), Int(f.frames_spanned), Int(long(f.tracks)),
                          Int(long(f.full)), Int(long(f.observations)),
                          f.file.has_failed ? Int(long(f.flagged)) : std::string("no failed column")});
      }
      s.Add(std::move(t), "Tracks files (bootstrap output, KITTI import, or merged):");
    }
    Table t{{"quantity", "paper (Udacity, 20 fps)"}, {}};
    for (const auto& r : in_.train) t.head.push_back(r.label);
    auto row = [&](const std::string& q, const std::string& paper, auto f) {
      std::vector<std::string> cells{q, paper};
      for (const auto& r : in_.train) cells.push_back(f(r));
      t.rows.push_back(cells);
    };
    row("frames", "30,000", [&](const TrainRun& r) {
      const TracksInfo* ti = TracksOf(r);
      return ti ? Int(ti->frames_spanned) + " (spanned by tracks)" : std::string("—");
    });
    row("tracks (vehicles x windows)", "—", [&](const TrainRun& r) { return Num(r.report, {"counts", "tracks"}, 0); });
    row("gap-free runs", "—", [&](const TrainRun& r) { return Num(r.report, {"counts", "runs"}, 0); });
    row("50-step sequences (windows)", "1,281", [&](const TrainRun& r) { return Num(r.report, {"counts", "windows"}, 0); });
    row("train / validation / test", "1,024 / — / 257", [&](const TrainRun& r) {
      return Num(r.report, {"counts", "train"}, 0) + " / " + Num(r.report, {"counts", "val"}, 0) + " / " +
             Num(r.report, {"counts", "test"}, 0);
    });
    row("split", "random 80/20", [&](const TrainRun& r) { return Str(r.report, {"settings", "split"}); });
    row("flagged by the failure test", "580", [&](const TrainRun& r) {
      const TracksInfo* ti = TracksOf(r);
      return ti && ti->file.has_failed ? Int(long(ti->flagged)) + " of " + Int(long(ti->tracks)) + " tracks" : std::string("—");
    });
    row("failures found by a human", "553", [&](const TrainRun&) {
      long long n = 0;
      bool any = false;
      for (const auto& rs : in_.review_stats) {
        const Json* c = At(rs.j, {"confusion"});
        if (c) {
          any = true;
          n += c->value("tp", 0LL) + c->value("fn", 0LL);
        }
      }
      return any ? Int(n) + " (trajcast review labels)" : std::string("not run (no review labels)");
    });
    row("failed tracks skipped by train", "0 (kept all)", [&](const TrainRun& r) { return Num(r.report, {"counts", "skipped_failed_tracks"}, 0); });
    if (!in_.train.empty()) s.Add(std::move(t), "The paper's data beside each training run's:");
    return s;
  }

  const TracksInfo* TracksOf(const TrainRun& r) const {
    const std::string sha = Str(r.report, {"tracks", "sha256"}, "");
    for (const auto& t : in_.tracks) {
      if (t.sha256 == sha) return &t;
    }
    return nullptr;
  }

  Section Table1() {
    Section s{"table1", "Table 1: test MSE per horizon block (px^2)", {}};
    if (in_.train.empty()) {
      NotRun(&s, "no training run (report.json) among the inputs");
      return s;
    }
    for (const auto& r : in_.train) {
      const Json& m = r.report.value("methods", Json::object());
      std::vector<std::string> blocks;
      if (const Json* b = At(r.report, {"blocks"}); b && b->is_array()) {
        for (const auto& x : *b) blocks.push_back(Cell(x));
      }
      Table t{{"method"}, {}};
      for (const auto& b : blocks) t.head.push_back(b);
      const bool paper_blocks = blocks.size() == 5;
      if (paper_blocks) {
        std::vector<std::string> row{"paper: independent CNN"};
        for (const char* v : kPaperBlockText) row.push_back(v);
        t.rows.push_back(row);
      }
      for (const auto& pr : MethodRows()) {
        if (!m.contains(pr.key)) continue;
        std::vector<std::string> row{pr.key};
        if (const Json* bm = At(m, {pr.key, "block_mse"}); bm && bm->is_array()) {
          for (const auto& x : *bm) row.push_back(x.is_number() ? Fmt(x.get<double>(), 1) : "—");
        }
        row.resize(t.head.size(), "—");
        t.rows.push_back(row);
      }
      s.Add(std::move(t), "Run " + r.label + " (" + Num(r.report, {"counts", "test"}, 0) + " test windows)" +
                              (paper_blocks ? "; first row: the paper's independent CNN (its Table 1)." : "; block layout differs from the paper's 5 blocks."));
    }
    return s;
  }

  Section Table2() {
    Section s{"table2", "Table 2: test MSE of every method (px^2), the paper's beside ours", {}};
    if (in_.train.empty()) {
      NotRun(&s, "no training run (report.json) among the inputs");
      return s;
    }
    s.Text("MSE in px^2 is the mean over x, y and all future steps; ADE/FDE in px. Note: the paper's "
           "'Independent CNN 15,181.6' is the SUM of its five block MSEs (558.3 + 1,574.4 + 2,684.4 + 4,172.1 + 6,192.5); "
           "their mean, comparable to every other row, is 3,036.31, which would beat its joint CNN (3,393.64). "
           "Both are shown. The paper's baseline order (mean beating last value and linear regression) is implausible "
           "for moving vehicles; our numbers are what the data gives, not tuned towards the paper's.");
    Table t{{"method", "paper MSE"}, {}};
    for (const auto& r : in_.train) {
      t.head.push_back(r.label + ": MSE");
      t.head.push_back("ADE / FDE");
    }
    for (const auto& pr : MethodRows()) {
      const std::string key = pr.key == std::string("cnn_independent_sum") ? "cnn_independent" : pr.key;
      bool any = false;
      for (const auto& r : in_.train) any = any || (r.report.contains("methods") && r.report["methods"].contains(key));
      if (!any && !pr.mse) continue;
      std::vector<std::string> row{pr.label, pr.mse ? pr.mse : "—"};
      for (const auto& r : in_.train) {
        const Json& m = r.report.value("methods", Json::object());
        if (!m.contains(key)) {
          row.push_back("not run");
          row.push_back("");
          continue;
        }
        if (pr.key == std::string("cnn_independent_sum")) {
          row.push_back(Num(m, {"cnn_independent", "block_mse_sum"}, 1));
          row.push_back("");
        } else {
          std::string mse = Num(m, {key.c_str(), "mse"}, 1);
          if (r.report.value("best_method", std::string()) == key) mse += " (best)";
          row.push_back(mse);
          row.push_back(Num(m, {key.c_str(), "ade"}, 1) + " / " + Num(m, {key.c_str(), "fde"}, 1));
        }
      }
      t.rows.push_back(row);
    }
    s.Add(std::move(t));
    // Training cost of the CNNs.
    Table c{{"run", "method", "epochs", "training seconds", "parameters per network"}, {}};
    for (const auto& r : in_.train) {
      for (const char* k : {"cnn_joint", "cnn_independent", "cnn_iterative"}) {
        if (!At(r.report, {"methods", k, "training"})) continue;
        c.rows.push_back({r.label, k, Num(r.report, {"methods", k, "training", "epochs_done"}, 0),
                          Num(r.report, {"methods", k, "training", "seconds_total"}, 1),
                          Num(r.report, {"methods", k, "training", "parameters_per_network"}, 0)});
      }
    }
    if (!c.rows.empty()) s.Add(std::move(c), "CNN training (early stopping on validation; the paper trained 10,000 epochs, 28-48 h on a GTX 1080 Ti):");
    return s;
  }

  // Cross-validation: optional fields, read defensively, shown as found.
  Section CrossValidation() {
    Section s{"cv", "Cross-validation (when the run has it)", {}};
    bool any = false;
    for (const auto& r : in_.train) {
      for (const char* k : {"cross_validation", "folds", "cv"}) {
        const Json* cv = At(r.report, {k});
        if (!cv) continue;
        any = true;
        Table t{{"field", "value"}, {}};
        Flatten(*cv, "", &t);
        s.Add(std::move(t), "Run " + r.label + ", report.json \"" + k + "\":");
      }
      Table per{{"method", "field", "value"}, {}};
      if (const Json* m = At(r.report, {"methods"}); m && m->is_object()) {
        for (auto it = m->begin(); it != m->end(); ++it) {
          for (const char* k : {"cv", "cross_validation", "folds", "interval", "ci95", "ci"}) {
            if (!it->is_object() || !it->contains(k)) continue;
            Table tmp{{}, {}};
            Flatten((*it)[k], k, &tmp);
            for (auto& row : tmp.rows) per.rows.push_back({it.key(), row[0], row[1]});
          }
        }
      }
      if (!per.rows.empty()) {
        any = true;
        s.Add(std::move(per), "Run " + r.label + ", per method:");
      }
    }
    if (!any) NotRun(&s, "no run among the inputs has cross-validation results (trajcast train --folds)");
    return s;
  }

  void Flatten(const Json& j, const std::string& prefix, Table* t) {
    if (t->rows.size() > 400) return;
    if (j.is_object()) {
      for (auto it = j.begin(); it != j.end(); ++it) Flatten(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), t);
    } else if (j.is_array() && j.size() > 0 && j.size() <= 12 && (j[0].is_object())) {
      for (size_t i = 0; i < j.size(); ++i) Flatten(j[i], prefix + "[" + std::to_string(i) + "]", t);
    } else {
      t->rows.push_back({prefix, Cell(j)});
    }
  }

  Section Fig1() {
    Section s{"fig1", "Fig. 1: tracked vehicles drawn on frames (bootstrap review sheets)", {}};
    if (in_.reviews.empty()) {
      NotRun(&s, "no bootstrap review folder (trajcast bootstrap --review DIR) among the inputs");
      return s;
    }
    size_t sheets = 0;
    std::vector<fs::path> flagged, ok;
    for (const auto& [d, r] : in_.reviews) {
      // One sheet per review folder first, then more while under the limit.
      if (!r.sheets.empty() && sheets < o_.max_sheets) {
        FileFigure(&s, r.sheets.front(), "Window sheet: 6 frames of one window, every tracked vehicle's box and id ('!' = flagged by the failure test)");
        ++sheets;
      }
      for (const auto& p : r.strips) ok.push_back(p);
    }
    for (const auto& [d, r] : in_.reviews) {
      for (size_t i = 1; i < r.sheets.size() && sheets < o_.max_sheets; ++i, ++sheets) {
        FileFigure(&s, r.sheets[i], "Window sheet");
      }
    }
    // Strips: flagged tracks first (the tracks CSVs say which), then others.
    std::set<std::pair<std::string, int64_t>> failed;
    for (const auto& t : in_.tracks) {
      for (const auto& tr : t.file.tracks) {
        if (tr.failed) failed.insert({tr.sequence, tr.track_id});
      }
    }
    static const std::regex strip_re(R"(^(.*)_w(\d+)_t(\d+)\.png$)");
    std::vector<fs::path> bad, good;
    for (const auto& p : ok) {
      std::smatch m;
      const std::string n = p.filename().string();
      if (std::regex_match(n, m, strip_re) && failed.count({m[1].str(), std::stoll(m[3].str())})) {
        bad.push_back(p);
      } else {
        good.push_back(p);
      }
    }
    size_t shown = 0;
    for (size_t i = 0; shown < o_.max_strips && (i < bad.size() || i < good.size()); ++i) {
      if (i < bad.size() && shown < o_.max_strips) {
        FileFigure(&s, bad[i], "Track strip, flagged as failed: crops at the first, middle and last frame, and the path on the first frame");
        ++shown;
      }
      if (i < good.size() && shown < o_.max_strips) {
        FileFigure(&s, good[i], "Track strip, not flagged");
        ++shown;
      }
    }
    size_t total = 0;
    for (const auto& [d, r] : in_.reviews) total += r.strips.size();
    s.Text(std::to_string(shown) + " of " + std::to_string(total) + " track strips shown; every strip is on the review page (review.html in each review folder).");
    return s;
  }

  Section Fig2() {
    Section s{"fig2", "Fig. 2: trajectories in the image", {}};
    std::vector<const TracksInfo*> sources;
    for (const auto& r : in_.train) {
      if (const TracksInfo* t = TracksOf(r); t && std::find(sources.begin(), sources.end(), t) == sources.end()) sources.push_back(t);
    }
    if (sources.empty() && !in_.tracks.empty()) sources.push_back(&in_.tracks.front());
    if (sources.empty()) {
      NotRun(&s, "no tracks CSV among the inputs");
      return s;
    }
    int n = 0;
    for (const TracksInfo* t : sources) {
      plot::Chart c;
      c.title = "Trajectories in the image: " + t->path.filename().string();
      c.x_label = "x (px)";
      c.y_label = "-y (px; image top is up)";
      size_t drawn = 0;
      const size_t step = std::max<size_t>(1, (t->file.tracks.size() + o_.max_fig2_tracks - 1) / o_.max_fig2_tracks);
      for (size_t i = 0; i < t->file.tracks.size(); i += step) {
        const auto& tr = t->file.tracks[i];
        plot::Series se;
        se.style = tr.failed ? plot::Style::kDashed : plot::Style::kLine;
        for (const auto& ob : tr.observations) {
          se.x.push_back(ob.cx);
          se.y.push_back(-ob.cy);
        }
        c.series.push_back(std::move(se));
        ++drawn;
      }
      plot::Series start{"track start", {}, {}, plot::Style::kPoints, plot::Color{0, 0, 0}};
      for (size_t i = 0; i < t->file.tracks.size(); i += step) {
        const auto& tr = t->file.tracks[i];
        if (tr.observations.empty()) continue;
        start.x.push_back(tr.observations.front().cx);
        start.y.push_back(-tr.observations.front().cy);
      }
      c.series.push_back(std::move(start));
      GenFigure(&s, "fig2_trajectories_" + std::to_string(n++) + ".png", Png(plot::RenderChart(c, 900, 560)),
                "Box-centre paths of " + std::to_string(drawn) + " of " + std::to_string(t->file.tracks.size()) +
                    " tracks of " + Rel(t->path, html_dir_) + " (dashed: flagged as failed; dots: where each track starts). "
                    "The paper drew sampled trajectories in 3-D (x, y, t); this is the image plane.");
    }
    return s;
  }

  Section Fig3() {
    Section s{"fig3", "Fig. 3: one test trajectory: past, truth and every method's forecast", {}};
    bool any = false;
    for (const auto& r : in_.train) {
      const fs::path p = r.dir / "fig3_trajectory.png";
      if (fs::exists(p)) {
        FileFigure(&s, p, "Run " + r.label + ": x and y against time of one test window: the observed past, the true future, and each method's forecast");
        any = true;
      }
    }
    if (!any) NotRun(&s, "no training run with fig3_trajectory.png among the inputs");
    return s;
  }

  Section Fig45() {
    Section s{"fig45", "Fig. 4 and 5: learning curves and per-block errors", {}};
    bool any = false;
    for (const auto& r : in_.train) {
      const std::vector<std::pair<std::string, std::string>> files = {
          {"learning_curves.png", "Fig. 4a: validation MSE per epoch of every CNN strategy"},
          {"learning_joint.png", "Training and validation MSE of the joint CNN"},
          {"fig4b_joint_blocks.png", "Fig. 4b: the joint CNN's validation MSE per horizon block (its sub-tasks)"},
          {"learning_independent.png", "Training and validation MSE of the independent CNNs"},
          {"fig5_independent.png", "Fig. 5: learning curves of the independent CNN of each horizon block"},
          {"learning_iterative.png", "Training and validation MSE of the iterative (one-step) CNN"}};
      for (const auto& [f, cap] : files) {
        if (fs::exists(r.dir / f)) {
          FileFigure(&s, r.dir / f, "Run " + r.label + ". " + cap);
          any = true;
        }
      }
      // Per-block test MSE of every method, from report.json.
      const Json& m = r.report.value("methods", Json::object());
      plot::Chart c;
      c.title = "Test MSE per horizon block";
      c.x_label = "horizon block (index)";
      c.y_label = "MSE (px^2, log)";
      c.log_y = true;
      for (const auto& pr : MethodRows()) {
        const Json* bm = At(m, {pr.key, "block_mse"});
        if (!bm || !bm->is_array()) continue;
        plot::Series se{pr.key, {}, {}, plot::Style::kLinePoints};
        for (size_t i = 0; i < bm->size(); ++i) {
          se.x.push_back(double(i + 1));
          se.y.push_back((*bm)[i].is_number() ? (*bm)[i].get<double>() : NAN);
        }
        c.series.push_back(std::move(se));
      }
      if (At(r.report, {"blocks"}) && r.report["blocks"].size() == 5) {
        plot::Series se{"paper: independent", {}, {}, plot::Style::kDashed, plot::Color{0, 0, 0}};
        for (int i = 0; i < 5; ++i) {
          se.x.push_back(i + 1);
          se.y.push_back(kPaperBlocks[i]);
        }
        c.series.push_back(std::move(se));
      }
      if (!c.series.empty()) {
        GenFigure(&s, "blocks_" + SafeName(r) + ".png", Png(plot::RenderChart(c, 900, 520)),
                  "Run " + r.label + ": test MSE per horizon block (" + Str(r.report, {"blocks"}) + ") of every method; dashed black: the paper's independent CNN");
        any = true;
      }
    }
    if (!any) NotRun(&s, "no training run among the inputs");
    return s;
  }

  std::string SafeName(const TrainRun& r) const {
    std::string n = Rel(r.dir, html_dir_);
    for (char& ch : n) {
      if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
    }
    return n;
  }

  Section Horizon() {
    Section s{"horizon", "Error against horizon", {}};
    bool any = false;
    for (const auto& r : in_.train) {
      const Json& m = r.report.value("methods", Json::object());
      const double alpha = r.report.value("alpha", 25.0);
      plot::Chart c;
      c.title = "Test RMSE per future step";
      c.x_label = "future step (frames after the last observation)";
      c.y_label = "RMSE (px)";
      Table t{{"method", "step 1", "step 5", "step 10", "step 15", "step 20", "step 25 (last)"}, {}};
      for (const auto& pr : MethodRows()) {
        const Json* ps = At(m, {pr.key, "per_step_rmse"});
        if (!ps || !ps->is_array() || ps->empty()) continue;
        plot::Series se{pr.key, {}, {}, plot::Style::kLine};
        for (size_t i = 0; i < ps->size(); ++i) {
          se.x.push_back(double(i + 1));
          se.y.push_back((*ps)[i].is_number() ? (*ps)[i].get<double>() : NAN);
        }
        c.series.push_back(std::move(se));
        std::vector<std::string> row{pr.key};
        for (size_t k : {size_t(1), size_t(5), size_t(10), size_t(15), size_t(20), ps->size()}) {
          row.push_back(k <= ps->size() && (*ps)[k - 1].is_number() ? Fmt((*ps)[k - 1].get<double>(), 1) : "—");
        }
        t.rows.push_back(row);
      }
      (void)alpha;
      if (c.series.empty()) continue;
      GenFigure(&s, "horizon_" + SafeName(r) + ".png", Png(plot::RenderChart(c, 900, 520)),
                "Run " + r.label + ": root mean squared error (over x and y) at each future step, every method");
      s.Add(std::move(t), "Run " + r.label + ", RMSE (px) at selected steps:");
      any = true;
    }
    if (!any) NotRun(&s, "no training run with per-step errors among the inputs");
    return s;
  }

  Section FailureTest() {
    Section s{"failure", "The failure test against truth (precision / recall)", {}};
    if (in_.scores.empty()) {
      NotRun(&s, "no bootstrap scores (trajcast bootstrap --truth) among the inputs");
    } else {
      s.Text("Positive = tracking failed. A track truly failed when it is unmatched, its vehicle leaves the frame, "
             "its end error exceeds half the truth box width, or its vehicle is on the opposite carriageway "
             "(toolchain/bootstrap/scoring.h). The paper reported 580 flagged against 553 found by a human, without "
             "precision or recall.");
      Table t{{"scores", "sequence", "tracks", "matched", "mean centre error px", "median track px", "tp", "fp", "fn", "tn",
               "precision", "recall", "fps"}, {}};
      long long tp = 0, fp = 0, fn = 0, tn = 0;
      for (const auto& sc : in_.scores) {
        const Json& f = sc.j["failure_test"];
        tp += f.value("tp", 0LL);
        fp += f.value("fp", 0LL);
        fn += f.value("fn", 0LL);
        tn += f.value("tn", 0LL);
        t.rows.push_back({Rel(sc.path, html_dir_), Str(sc.j, {"sequence"}), Num(sc.j, {"tracks"}, 0), Num(sc.j, {"matched"}, 0),
                          Num(sc.j, {"mean_centre_error_px"}, 2), Num(sc.j, {"median_track_error_px"}, 2),
                          Num(f, {"tp"}, 0), Num(f, {"fp"}, 0), Num(f, {"fn"}, 0), Num(f, {"tn"}, 0),
                          Num(f, {"precision"}, 2, "undefined"), Num(f, {"recall"}, 2, "undefined"), Num(sc.j, {"fps"}, 1)});
      }
      t.rows.push_back({"all", "", "", "", "", "", Int(tp), Int(fp), Int(fn), Int(tn),
                        tp + fp ? Fmt(double(tp) / double(tp + fp), 2) : "undefined",
                        tp + fn ? Fmt(double(tp) / double(tp + fn), 2) : "undefined", ""});
      s.Add(std::move(t));
    }
    if (!in_.review_stats.empty()) {
      Table t{{"review", "tracks", "kept", "dropped", "labelled", "tp", "fp", "fn", "tn", "precision", "recall", "kappa"}, {}};
      for (const auto& rs : in_.review_stats) {
        t.rows.push_back({Rel(rs.path, html_dir_), Num(rs.j, {"tracks"}, 0), Num(rs.j, {"kept"}, 0), Num(rs.j, {"dropped"}, 0),
                          Num(rs.j, {"labelled"}, 0), Num(rs.j, {"confusion", "tp"}, 0), Num(rs.j, {"confusion", "fp"}, 0),
                          Num(rs.j, {"confusion", "fn"}, 0), Num(rs.j, {"confusion", "tn"}, 0),
                          Num(rs.j, {"precision"}, 2, "undefined"), Num(rs.j, {"recall"}, 2, "undefined"),
                          Num(rs.j, {"kappa"}, 2, "undefined")});
      }
      s.Add(std::move(t), "Against a person's labels (trajcast review --json):");
    } else {
      s.Text("Against a person's labels: not run (no trajcast review --json statistics among the inputs).");
    }
    return s;
  }

  Section Runtime() {
    Section s{"runtime", "The runtime under firmware_sim: latency, deadline, degradation, work, arena", {}};
    if (in_.sims.empty()) {
      NotRun(&s, "no firmware_sim report among the inputs");
      return s;
    }
    Table t{{"quantity"}, {}};
    for (const auto& sim : in_.sims) t.head.push_back(Rel(sim.path, html_dir_));
    auto row = [&](const std::string& q, auto f) {
      std::vector<std::string> cells{q};
      for (const auto& sim : in_.sims) cells.push_back(f(sim.j));
      t.rows.push_back(cells);
    };
    auto ms = [](const Json& j, const char* k) {
      const auto v = Dbl(j, {"latency_us", k});
      return v ? Duration(*v) : std::string("—");
    };
    row("model", [&](const Json& j) { return fs::path(Str(j, {"inputs", "model"}, "")).filename().string() + " (" + Str(j, {"model", "strategy"}, "?") + ")"; });
    row("tracks", [&](const Json& j) { return fs::path(Str(j, {"inputs", "tracks"}, "")).filename().string(); });
    row("frames", [&](const Json& j) { return Num(j, {"frames"}, 0); });
    row("forecasts (network + degraded)", [&](const Json& j) { return Num(j, {"forecasts"}, 0); });
    row("degraded to constant velocity", [&](const Json& j) { return Num(j, {"degraded_forecasts"}, 0); });
    row("most vehicles at once", [&](const Json& j) { return Num(j, {"vehicles_max"}, 0); });
    row("deadline per frame", [&](const Json& j) { return Fmt(Dbl(j, {"deadline_us"}).value_or(NAN) / 1000, 2) + " ms"; });
    row("deadline misses", [&](const Json& j) { return Num(j, {"deadline_misses"}, 0); });
    row("latency median", [&](const Json& j) { return ms(j, "median"); });
    row("latency p99", [&](const Json& j) { return ms(j, "p99"); });
    row("latency p99.9", [&](const Json& j) { return ms(j, "p999"); });
    row("latency max", [&](const Json& j) { return ms(j, "max"); });
    row("work per forecast (multiply-adds)", [&](const Json& j) { return Num(j, {"work_per_forecast", "multiply_adds"}, 0); });
    row("kernel calls per forecast", [&](const Json& j) { return Num(j, {"work_per_forecast", "kernel_calls"}, 0); });
    row("work constant over the replay", [&](const Json& j) { return Str(j, {"work_per_forecast", "constant"}); });
    row("arena bytes", [&](const Json& j) { return Num(j, {"arena_bytes"}, 0); });
    row("heap allocations after Init", [&](const Json& j) { return Num(j, {"heap_allocations_after_init"}, 0) + (Str(j, {"heap", "counter_verified"}, "") == "true" ? " (counter verified)" : ""); });
    row("ADE / FDE, all forecasts (px)", [&](const Json& j) { return Num(j, {"ade"}, 2) + " / " + Num(j, {"fde"}, 2); });
    row("ADE / FDE, network only", [&](const Json& j) { return Num(j, {"accuracy", "network", "ade"}, 2) + " / " + Num(j, {"accuracy", "network", "fde"}, 2); });
    row("ADE / FDE, constant velocity on the same steps", [&](const Json& j) {
      return Num(j, {"accuracy", "constant_velocity_baseline", "ade"}, 2) + " / " + Num(j, {"accuracy", "constant_velocity_baseline", "fde"}, 2);
    });
    s.Add(std::move(t));
    for (const auto& sim : in_.sims) {
      const Json* e = At(sim.j, {"timing", "histogram", "bin_edges_us"});
      const Json* c = At(sim.j, {"timing", "histogram", "counts"});
      if (!e || !c || !e->is_array() || !c->is_array() || e->size() != c->size() + 1 || c->empty()) {
        s.Text("Latency histogram of " + Rel(sim.path, html_dir_) + ": not in the report.");
        continue;
      }
      plot::Histogram h;
      h.title = "Per-frame compute time";
      h.x_label = "latency (ms)";
      h.y_label = "frames (log)";
      h.log_y = true;
      for (const auto& x : *e) h.bin_edges.push_back(x.get<double>() / 1000);
      for (const auto& x : *c) h.counts.push_back(x.get<double>());
      for (const char* k : {"median", "p99"}) {
        if (auto v = Dbl(sim.j, {"latency_us", k})) h.vertical_markers.push_back(*v / 1000);
      }
      const double deadline = Dbl(sim.j, {"deadline_us"}).value_or(NAN) / 1000;
      const bool deadline_inside = std::isfinite(deadline) && deadline <= h.bin_edges.back() * 1.5;
      if (deadline_inside) h.vertical_markers.push_back(deadline);
      GenFigure(&s, "latency_" + std::to_string(&sim - in_.sims.data()) + ".png", Png(plot::RenderHistogram(h, 900, 480)),
                "Latency histogram of " + Rel(sim.path, html_dir_) + " (dashed: median, p99" +
                    (deadline_inside ? ", deadline " + Fmt(deadline, 1) + " ms" : "; the deadline, " + Fmt(deadline, 1) + " ms, is off the right end") + ")");
    }
    return s;
  }

  Section Export() {
    Section s{"export", "Export and inspect", {}};
    if (in_.inspect_texts.empty() && in_.models.empty()) {
      NotRun(&s, "no model file (.tcm) or inspect output among the inputs");
      return s;
    }
    for (const auto& p : in_.inspect_texts) {
      std::string t = ReadFileText(p.string());
      if (t.size() > 20000) t = t.substr(0, 20000) + "\n... (cut)";
      s.Text("Output of trajcast export / inspect (" + Rel(p, html_dir_) + "):");
      s.Pre(t);
    }
    if (in_.inspect_texts.empty()) s.Text("Model files found (sizes and hashes above); no inspect output (*inspect*.txt) among the inputs.");
    return s;
  }

  Section InputsList() {
    Section s{"inputs", "Inputs read", {}};
    std::string list;
    std::vector<std::string> u = in_.used;
    std::sort(u.begin(), u.end());
    u.erase(std::unique(u.begin(), u.end()), u.end());
    for (const auto& p : u) list += Rel(p, html_dir_) + "\n";
    s.Pre(list.empty() ? "(none)" : list);
    return s;
  }

  static std::string UtcNow() {
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
  }

  const ReportOptions& o_;
  Inputs in_;
  fs::path html_dir_, md_dir_, files_dir_;

 public:
  const Inputs& inputs() const { return in_; }
};

// ---------------------------------------------------------------- rendering
constexpr const char* kCss = R"CSS(
body{font-family:system-ui,-apple-system,"DejaVu Sans",sans-serif;max-width:1180px;margin:0 auto;padding:16px 24px;color:#222;line-height:1.4}
h1{font-size:26px;margin-bottom:4px}h2{font-size:20px;border-bottom:1px solid #ccc;padding-bottom:3px;margin-top:32px}
nav{font-size:13px;columns:2;background:#f6f6f6;padding:8px 16px;border-radius:4px}
nav a{color:#0060a0;text-decoration:none}
table{border-collapse:collapse;margin:8px 0 16px 0;font-size:13px;display:block;overflow-x:auto}
th,td{border:1px solid #ccc;padding:3px 7px;text-align:left;vertical-align:top}
th{background:#eef2f6}
tr:nth-child(even) td{background:#fafafa}
td:not(:first-child){font-variant-numeric:tabular-nums}
figure{margin:12px 0 20px 0}figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:13px;color:#444}
pre{background:#f6f6f6;padding:8px;overflow-x:auto;font-size:12px}
.notrun{color:#a05000;font-weight:600}
.meta{color:#666;font-size:13px}
)CSS";

std::string RenderHtml(const std::string& title, const std::vector<Section>& sections) {
  std::string h = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>" + HtmlEscape(title) +
                  "</title>\n<style>" + kCss + "</style></head><body>\n<h1>" + HtmlEscape(title) + "</h1>\n" +
                  "<p class=\"meta\">One self-contained file: every figure is embedded. Sections whose inputs were not "
                  "given say &ldquo;not run&rdquo;.</p>\n<nav>";
  for (const auto& s : sections) h += "<div><a href=\"#" + s.id + "\">" + HtmlEscape(s.title) + "</a></div>";
  h += "</nav>\n";
  for (const auto& s : sections) {
    h += "<section id=\"" + s.id + "\"><h2>" + HtmlEscape(s.title) + "</h2>\n";
    for (const auto& b : s.blocks) {
      switch (b.kind) {
        case Block::Kind::kText: h += "<p>" + HtmlEscape(b.text) + "</p>\n"; break;
        case Block::Kind::kNotRun: h += "<p class=\"notrun\">not run: " + HtmlEscape(b.text) + "</p>\n"; break;
        case Block::Kind::kPre: h += "<pre>" + HtmlEscape(b.text) + "</pre>\n"; break;
        case Block::Kind::kFigure:
          h += "<figure><img alt=\"" + HtmlEscape(b.text) + "\" src=\"" + DataUri("image/png", b.png) +
               "\"><figcaption>" + HtmlEscape(b.text) + "</figcaption></figure>\n";
          break;
        case Block::Kind::kTable: {
          h += "<table><thead><tr>";
          for (const auto& c : b.table.head) h += "<th>" + HtmlEscape(c) + "</th>";
          h += "</tr></thead><tbody>\n";
          for (const auto& r : b.table.rows) {
            h += "<tr>";
            for (const auto& c : r) h += "<td>" + HtmlEscape(c) + "</td>";
            h += "</tr>\n";
          }
          h += "</tbody></table>\n";
          break;
        }
      }
    }
    h += "</section>\n";
  }
  h += "</body></html>\n";
  return h;
}

std::string MdCell(std::string s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += "\\|";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out;
}

std::string RenderMd(const std::string& title, const std::vector<Section>& sections) {
  std::string m = "# " + title + "\n\nThe HTML file beside this one is the same report with every figure embedded; "
                  "here figures are links to the PNG files.\n\n";
  for (const auto& s : sections) {
    m += "## " + s.title + "\n\n";
    for (const auto& b : s.blocks) {
      switch (b.kind) {
        case Block::Kind::kText: m += b.text + "\n\n"; break;
        case Block::Kind::kNotRun: m += "**not run**: " + b.text + "\n\n"; break;
        case Block::Kind::kPre: m += "```\n" + b.text + (b.text.empty() || b.text.back() != '\n' ? "\n" : "") + "```\n\n"; break;
        case Block::Kind::kFigure: m += "![figure](" + b.md_ref + ")\n\n" + b.text + "\n\n"; break;
        case Block::Kind::kTable: {
          m += "|";
          for (const auto& c : b.table.head) m += " " + MdCell(c) + " |";
          m += "\n|";
          for (size_t i = 0; i < b.table.head.size(); ++i) m += "---|";
          m += "\n";
          for (const auto& r : b.table.rows) {
            m += "|";
            for (size_t i = 0; i < b.table.head.size(); ++i) m += " " + MdCell(i < r.size() ? r[i] : "") + " |";
            m += "\n";
          }
          m += "\n";
          break;
        }
      }
    }
  }
  return m;
}

}  // namespace

ReportSummary WriteReport(const ReportOptions& options) {
  ReportOptions o = options;
  if (o.out_html.empty()) throw std::runtime_error("--out is required");
  if (o.out_md.empty()) o.out_md = fs::path(o.out_html).replace_extension(".md").string();
  if (o.inputs.empty()) throw std::runtime_error("no run directory given");
  Builder b(o, Discover(o.inputs));
  const std::vector<Section> sections = b.Build();
  ReportSummary s = b.summary;
  const Inputs& in = b.inputs();
  s.train_runs = in.train.size();
  s.sims = in.sims.size();
  s.scores = in.scores.size();
  s.review_dirs = in.reviews.size();
  s.tracks_files = in.tracks.size();
  const std::string html = RenderHtml(o.title, sections);
  formats::WriteFileAtomically(o.out_html, html);
  if (!b.generated.empty()) formats::EnsureDirectory(b.generated.front().first.parent_path().string());
  for (const auto& [p, png] : b.generated) formats::WriteFileAtomically(p.string(), png);
  formats::WriteFileAtomically(o.out_md, RenderMd(o.title, sections));
  s.html_path = o.out_html;
  s.md_path = o.out_md;
  s.html_bytes = html.size();
  return s;
}

}  // namespace trajcast::report
