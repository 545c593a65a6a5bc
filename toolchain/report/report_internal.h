// Internal to trajcast_report: the report's document model, its inputs, formatting helpers, the
// Builder that turns inputs into sections (report_sections.cc: data, tables, failure test;
// report_figures.cc: figures and the runtime), and the HTML/Markdown renderers (report_render.cc).
#ifndef TRAJCAST_TOOLCHAIN_REPORT_REPORT_INTERNAL_H_
#define TRAJCAST_TOOLCHAIN_REPORT_REPORT_INTERNAL_H_

#include "toolchain/report/report.h"

#include <algorithm>
#include <array>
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
#include "toolchain/train/methods.h"
#include "host/clock.h"
#include "host/version.h"
#include "host/plot/plot.h"

namespace trajcast::report::internal {
namespace fs = std::filesystem;
using Json = nlohmann::json;


// ---------------------------------------------------------------- the paper's printed numbers
// PAPER.md / paper.tex, Table 1: the independent CNN's test MSE per horizon block (px^2); their
// sum is what its Table 2 printed for that CNN. Every method's Table 2 value is in the method
// table (toolchain/train/methods.h).
inline constexpr double kPaperBlocks[5] = {558.28, 1574.35, 2684.40, 4172.05, 6192.45};
inline constexpr const char* kPaperBlockText[5] = {"558.28", "1574.35", "2684.40", "4172.05", "6192.45"};
inline constexpr const char* kPaperIndependentSum = "15181.55";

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

// ---------------------------------------------------------------- helpers (report_inputs.cc)
// The methods of `methods` (a report.json "methods" object, or an interval table's), in the
// paper's order (its methods first, then ours; names the method table lacks last).
std::vector<std::string> MethodsInPaperOrder(const Json& methods);
// A method's row label: the method table's, with why the paper has no number for it.
std::string MethodLabel(const std::string& name);
Json ReadJsonFile(const fs::path& p);
bool Has(const Json& j, const char* k);
void Classify(const fs::path& p, Inputs* in, std::set<fs::path>* seen);
Inputs Discover(const std::vector<std::string>& paths);
std::string Fmt(double v, int prec);
std::string Duration(double us);
std::string Int(long long v);
const Json* At(const Json& j, std::initializer_list<const char*> path);
std::string Num(const Json& j, std::initializer_list<const char*> path, int prec, const char* missing = "—");
std::optional<double> Dbl(const Json& j, std::initializer_list<const char*> path);
std::string Str(const Json& j, std::initializer_list<const char*> path, const char* missing = "—");
std::string Cell(const Json& v);
std::string Rel(const fs::path& p, const fs::path& base);
std::string Png(const plot::Image& img);
// A bootstrap score file's confusion counts {tp, fp, fn, tn}: the flags it applied (its selected
// checks combined, "combined"; older files: the KL test) or the KL test alone ("failure_test").
using Confusion = std::array<long long, 4>;
Confusion FlagCounts(const Json& score, bool kl_alone);
std::string Precision(const Confusion& c);  // "0.75", or "undefined" without a positive call
std::string Recall(const Confusion& c);

// ---------------------------------------------------------------- charts (report_figures.cc)
// A training run's (report.json) test MSE per horizon block of every method, with the paper's
// independent CNN when the blocks are the paper's five.
plot::Chart BlocksChart(const Json& report);
// Its RMSE per future step of every method; `steps` gets a row per method at selected steps.
plot::Chart HorizonChart(const Json& report, Table* steps);

// ---------------------------------------------------------------- rendering (report_render.cc)
std::string RenderHtml(const std::string& title, const std::vector<Section>& sections);
std::string RenderMd(const std::string& title, const std::vector<Section>& sections);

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
  std::string RunLabel(const TrainRun& r) const;

  void NotRun(Section* s, const std::string& why);

  // A figure from an existing PNG file.
  void FileFigure(Section* s, const fs::path& p, const std::string& caption);
  // A figure rendered here.
  void GenFigure(Section* s, const std::string& file, std::string png, const std::string& caption);

  // ---- sections
  Section Glance();

  Section WhatRan();

  // The paper's data against ours.
  Section DataTable();

  const TracksInfo* TracksOf(const TrainRun& r) const;

  Section Table1();

  Section Table2();
  void Table2Row(const std::string& key, Table* t) const;  // one method, every run
  void Table2IndependentSum(Table* t) const;

  // Cross-validation: optional fields, read defensively, shown as found.
  Section CrossValidation();
  // --repeats: the summary over repeats, the per-sequence table and the per-horizon figures.
  void RepeatSummary(Section* s, const TrainRun& r, const Json& summary);


  Section Fig1();

  Section Fig2();

  Section Fig3();

  Section Fig45();

  std::string SafeName(const TrainRun& r) const;

  Section Horizon();

  Section FailureTest();
  void FailureScores(Section* s);        // per scene: the flags applied, the KL test alone beside
  void FailureCombinations(Section* s);  // each check and every combination, summed over the scenes
  void FailureReview(Section* s);        // against a person's labels

  Section Runtime();

  Section Export();

  Section InputsList();


  const ReportOptions& o_;
  Inputs in_;
  fs::path html_dir_, md_dir_, files_dir_;

 public:
  const Inputs& inputs() const { return in_; }
};

}  // namespace trajcast::report::internal

#endif  // TRAJCAST_TOOLCHAIN_REPORT_REPORT_INTERNAL_H_
