#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <ostream>
#include <set>
#include <stdexcept>

#include "formats/atomic_file.h"
#include "toolchain/train/methods.h"
#include "toolchain/train/run.h"
#include "toolchain/train/run_internal.h"
#include "toolchain/train/stats.h"
#include "host/version.h"

// K-fold cross-validation by sequence, and the interval table shared with train and eval.
namespace trajcast::train {

using internal::Json;
namespace fs = std::filesystem;

namespace internal {

Json IntervalTable(const std::map<std::string, Matrix>& pred, const Matrix& truth,
                   const std::vector<std::string>& cluster, uint32_t resamples, uint64_t seed) {
  const ClusterBootstrap boot(cluster, resamples, seed);
  std::map<std::string, WindowErrors> errors;
  for (const auto& [name, p] : pred) errors[name] = PerWindowErrors(p, truth);
  // Resampling one sequence always draws the same windows: the "interval" would be the mean itself
  // and every difference would look significant. With fewer than two sequences lo/hi are null.
  const bool defined = boot.clusters() >= 2;
  auto iv = [defined](const Interval& i) {
    return defined ? Json{{"mean", i.mean}, {"lo", i.lo}, {"hi", i.hi}} : Json{{"mean", i.mean}, {"lo", nullptr}, {"hi", nullptr}};
  };
  Json table = {{"windows", truth.rows()}, {"sequences", boot.clusters()}, {"resamples", resamples},
                {"interval", defined ? "95 % percentile, cluster bootstrap over sequences"
                                     : "none: the test windows come from one sequence (a bootstrap over sequences needs two)"},
                {"methods", Json::object()}};
  const WindowErrors* kalman = errors.count("kalman") ? &errors.at("kalman") : nullptr;
  const WindowErrors* cv = errors.count("constant_velocity") ? &errors.at("constant_velocity") : nullptr;
  for (const auto& [name, e] : errors) {
    Json m = {{"mse", iv(boot.Mean(e.mse))}, {"ade", iv(boot.Mean(e.ade))}, {"fde", iv(boot.Mean(e.fde))}};
    if (kalman && name != "kalman") {
      m["minus_kalman"] = {{"mse", iv(boot.Difference(e.mse, kalman->mse))},
                           {"ade", iv(boot.Difference(e.ade, kalman->ade))},
                           {"fde", iv(boot.Difference(e.fde, kalman->fde))}};
    }
    if (cv) m["ade_over_constant_velocity"] = iv(boot.Ratio(e.ade, cv->ade));
    table["methods"][name] = m;
  }
  SetTableRanking(&table);
  return table;
}

void PrintIntervalTable(const Json& table, std::ostream& out, const std::string& title) {
  const size_t sequences = table.at("sequences").get<size_t>();
  out << "\n" << title << ": " << table.at("windows").get<size_t>() << " windows from " << sequences
      << (sequences == 1 ? " sequence" : " sequences");
  if (sequences >= 2) {
    out << "; mean [95 % interval], " << table.at("resamples").get<uint32_t>()
        << " bootstrap resamples of whole sequences\n";
  } else {
    out << "; means only: no interval and no verdict against Kalman from a single sequence\n";
  }
  if (table.contains("ranking") && !table.at("ranking").at("rankable").get<bool>()) {
    out << "too small to rank methods: " << table.at("ranking").at("reason").get<std::string>() << "\n";
  }
  const Json* summary = table.contains("summary_over_repeats") ? &table.at("summary_over_repeats").at("methods") : nullptr;
  const std::string over = summary ? "ADE / CV over " + std::to_string(table.at("summary_over_repeats").at("repeats").get<size_t>()) +
                                         " repeats"
                                   : "";
  char buf[512];
  std::snprintf(buf, sizeof buf, "%-26s %-26s %-22s %-22s %-24s %-22s %-24s %s\n", "method", "MSE px^2", "ADE px", "FDE px",
                "ADE - Kalman px", "ADE / CV", over.c_str(), "");
  out << buf;
  auto cell = [](const Json& j, int prec) {
    char b[96];
    if (j.at("lo").is_null()) {
      std::snprintf(b, sizeof b, "%.*f", prec, j.at("mean").get<double>());
    } else {
      std::snprintf(b, sizeof b, "%.*f [%.*f, %.*f]", prec, j.at("mean").get<double>(), prec, j.at("lo").get<double>(),
                    prec, j.at("hi").get<double>());
    }
    return std::string(b);
  };
  const Json& methods = table.at("methods");
  for (const auto& name : ReportOrder(MethodNames(table))) {
    const Json& m = methods.at(name);
    std::string vs = "--", mark;
    if (m.contains("minus_kalman")) {
      const Json& d = m.at("minus_kalman").at("ade");
      vs = cell(d, 2);
      if (!d.at("hi").is_null() && d.at("hi").get<double>() < 0) mark = "better than Kalman";
      if (!d.at("lo").is_null() && d.at("lo").get<double>() > 0) mark = "worse than Kalman";
    }
    const std::string ratio = m.contains("ade_over_constant_velocity") ? cell(m.at("ade_over_constant_velocity"), 3) : "--";
    std::string spread;
    if (summary && summary->contains(name) && !summary->at(name).at("ratio_to_cv_mean").is_null()) {
      const Json& r = summary->at(name);
      char b[96];
      if (r.at("ratio_to_cv_sd").is_null()) {
        std::snprintf(b, sizeof b, "%.3f (%zu)", r.at("ratio_to_cv_mean").get<double>(), r.at("repeats").get<size_t>());
      } else {
        std::snprintf(b, sizeof b, "%.3f ± %.3f (%zu)", r.at("ratio_to_cv_mean").get<double>(),
                      r.at("ratio_to_cv_sd").get<double>(), r.at("repeats").get<size_t>());
      }
      spread = b;
    }
    std::snprintf(buf, sizeof buf, "%-26s %-26s %-22s %-22s %-24s %-22s %-24s %s\n", name.c_str(), cell(m.at("mse"), 0).c_str(),
                  cell(m.at("ade"), 2).c_str(), cell(m.at("fde"), 1).c_str(), vs.c_str(), ratio.c_str(), spread.c_str(),
                  mark.c_str());
    out << buf;
  }
}

}  // namespace internal

namespace {

using internal::Evaluated;
using internal::FoldOutcome;

// One fold's part of report.json's "folds": its sequences, counts and every method's metrics.
Json FoldJson(uint32_t k, const Split& split, const internal::PartData& d, const FoldOutcome& f) {
  Json fj = {{"fold", k + 1}, {"test_sequences", split.test_sequences}, {"val_sequences", split.val_sequences},
             {"train_sequences", split.train_sequences}, {"val_motion_ratio", split.val_motion_ratio},
             {"counts", {{"train", d.data.train_past.rows()}, {"val", d.data.val_past.rows()},
                         {"test", d.test_past.rows()}}},
             {"methods", Json::object()}};
  for (const auto& [name, e] : f.results) {
    fj["methods"][name] = internal::MethodJson(e);
    if (f.training.count(name)) fj["methods"][name]["training"] = f.training.at(name);
  }
  fj["baselines"] = {{"kalman_q", f.baselines.kalman.q}, {"kalman_r", f.baselines.kalman.r},
                     {"ridge_lambda", f.baselines.ridge.lambda}, {"ridge_selection", f.baselines.ridge_selection.ToJson()},
                     {"smoothed_cv_span", f.baselines.smoothed_cv_span},
                     {"smoothed_ca_span", f.baselines.smoothed_ca_span}};
  return fj;
}

struct Pooled {
  Matrix truth;
  std::map<std::string, Matrix> preds;       // the methods every fold has
  std::map<std::string, Evaluated> results;  // their metrics on the pooled windows
};

// The folds' test windows in the order of the protocol's test windows (every window of the data
// set is a test window once), so the repeats' forecasts line up window by window.
Pooled Pool(const std::map<std::string, std::vector<Matrix>>& preds, const std::vector<Matrix>& truths,
            const std::vector<std::vector<size_t>>& rows_of_fold, uint32_t block) {
  Eigen::Index rows = 0;
  for (const auto& t : truths) rows += t.rows();
  auto place = [&](const std::vector<Matrix>& parts) {
    Matrix m(rows, truths.front().cols());
    for (size_t k = 0; k < parts.size(); ++k) {
      for (size_t i = 0; i < rows_of_fold[k].size(); ++i) {
        m.row(static_cast<Eigen::Index>(rows_of_fold[k][i])) = parts[k].row(static_cast<Eigen::Index>(i));
      }
    }
    return m;
  };
  Pooled p;
  p.truth = place(truths);
  for (const auto& [name, parts] : preds) {
    if (parts.size() != truths.size()) continue;
    p.preds[name] = place(parts);
    Evaluated e;
    e.pred = p.preds[name];
    e.metrics = ComputeMetrics(e.pred, p.truth, block);
    p.results[name] = std::move(e);
  }
  return p;
}

struct RepeatOutcome {
  Pooled pooled;
  Json table;     // the interval table on the pooled windows
  Json per_fold;  // FoldJson of every fold
  Json info;      // repeat, seeds, whether the paper's row ran
};

std::string FoldDir(const TrainSettings& s, uint32_t r, uint32_t k) {
  fs::path d(s.out);
  if (s.repeats > 1) d /= "repeat" + std::to_string(r + 1);
  return (d / ("fold" + std::to_string(k + 1))).string();
}

// Repeat r: the folds of seed + r, the CNNs of seed + r x ensemble, every fold fitted and scored.
RepeatOutcome RunRepeat(const TrainSettings& s, const internal::Protocol& p, uint32_t r, const Json& settings,
                        std::ostream& out) {
  using namespace internal;  // NOLINT: the run's shared pieces
  TrainSettings sr = s;
  sr.split.seed = s.split.seed + r;
  sr.cnn.seed = s.cnn.seed + r * s.ensemble;  // members use seed, seed + 1, ...: no two repeats share one
  sr.paper_row = r < PaperRepeats(s);
  const auto folds = FoldSequences(p.test_windows, s.folds, sr.split.seed);
  SplitOptions so = sr.split;
  so.alpha = s.alpha;
  std::map<std::string, std::vector<Matrix>> preds;  // per method, per fold
  std::vector<Matrix> truths;
  std::vector<std::vector<size_t>> rows_of_fold;
  RepeatOutcome o;
  o.per_fold = Json::array();
  const std::string tag = s.repeats > 1 ? "repeat " + std::to_string(r + 1) + "/" + std::to_string(s.repeats) + ", " : "";
  for (uint32_t k = 0; k < s.folds; ++k) {
    const Split split = FoldSplit(p.test_windows, folds, k, so);
    const PartData d = MakePartData(sr, p, split);
    out << tag << "fold " << k + 1 << "/" << s.folds << ": train " << d.data.train_past.rows() << " windows ("
        << split.train_sequences.size() << " sequences), val " << d.data.val_past.rows() << " ("
        << split.val_sequences.size() << "), test " << d.test_past.rows() << " (" << split.test_sequences.size()
        << "), validation motion ratio " << split.val_motion_ratio << "\n";
    const std::string dir = FoldDir(s, r, k);
    formats::EnsureDirectory(dir);
    const Json run_info = {{"settings", settings}, {"fingerprint", Fingerprint(settings, p.sha)}, {"fold", k + 1},
                           {"repeat", r + 1}, {"tracks_sha256", p.sha}, {"tool_version", kToolVersion}};
    const FoldOutcome f = FitAndScore(sr, d, dir, run_info, out);
    for (const auto& [name, e] : f.results) preds[name].push_back(e.pred);
    truths.push_back(d.test_future);
    rows_of_fold.push_back(split.test);
    o.per_fold.push_back(FoldJson(k, split, d, f));
  }
  o.pooled = Pool(preds, truths, rows_of_fold, s.cnn.report_block);
  std::vector<std::string> cluster;
  for (const Window& w : p.test_windows) cluster.push_back(w.sequence);
  o.table = IntervalTable(o.pooled.preds, o.pooled.truth, cluster, s.bootstrap, s.split.seed);
  o.info = {{"repeat", r + 1}, {"fold_seed", sr.split.seed}, {"cnn_seed", sr.cnn.seed}, {"paper_row", sr.paper_row}};
  return o;
}

// crossval.ridge_lambda: the ridge penalty of every fit (repeat by repeat, fold by fold), how it
// was chosen, and how many fits chose the edge of the (extended) grid.
Json RidgeLambdas(const std::vector<RepeatOutcome>& reps) {
  Json values = Json::array();
  size_t edge = 0, extended = 0, n = 0;
  std::set<std::string> how;
  for (const auto& r : reps) {
    for (const auto& f : r.per_fold) {
      const Json& sel = f.at("baselines").at("ridge_selection");
      values.push_back(sel.at("lambda"));
      edge += sel.at("at_grid_edge").get<bool>() ? 1 : 0;
      extended += sel.at("grid_extended").get<bool>() ? 1 : 0;
      how.insert(sel.at("method").get<std::string>());
      ++n;
    }
  }
  return {{"values", values}, {"fits", n}, {"at_grid_edge", edge}, {"grid_extended", extended},
          {"methods", std::vector<std::string>(how.begin(), how.end())}};
}

void PrintRidgeNote(const Json& rl, std::ostream& out) {
  double lo = INFINITY, hi = 0;
  for (const auto& v : rl.at("values")) lo = std::min(lo, v.get<double>()), hi = std::max(hi, v.get<double>());
  out << "ridge_cv_residual: lambda chosen by ";
  for (const auto& m : rl.at("methods")) out << m.get<std::string>() << " ";
  out << "in " << rl.at("fits").get<size_t>() << " fits, " << lo << " .. " << hi << "; grid extended in "
      << rl.at("grid_extended").get<size_t>() << ", still at the grid's edge in " << rl.at("at_grid_edge").get<size_t>()
      << (rl.at("at_grid_edge").get<size_t>() ? " (the penalty there is a bound, not a choice)" : "") << "\n";
}

// run.json of a --folds run: "folds" (R = 1, models in DIR/fold<k>/) or "repeats" (R > 1, each
// with its "folds", models in DIR/repeat<r>/fold<k>/); no per-window metrics.
void WriteRunJson(const TrainSettings& s, const std::string& path, const Json& tracks, const Json& settings,
                  const std::string& sha, const std::vector<RepeatOutcome>& reps) {
  Json run = {{"format", "trajcast-run"}, {"version", 1}, {"tool_version", kToolVersion}, {"created_utc", UtcNow()},
              {"tracks", tracks}, {"settings", settings}, {"fingerprint", internal::Fingerprint(settings, sha)}};
  auto strip = [](Json folds) {
    for (auto& f : folds) f.erase("methods");
    return folds;
  };
  if (s.repeats == 1) {
    run["folds"] = strip(reps.front().per_fold);
  } else {
    run["repeats"] = Json::array();
    for (const auto& r : reps) {
      Json rj = r.info;
      rj["folds"] = strip(r.per_fold);
      run["repeats"].push_back(rj);
    }
  }
  formats::WriteFileAtomically(path, run.dump(1));
}

}  // namespace

Json RunCrossVal(const TrainSettings& s_flags, std::ostream& out) {
  using namespace internal;  // NOLINT: the run's shared pieces
  ValidateSettings(s_flags);
  if (s_flags.folds < 2) throw std::runtime_error("--folds must be at least 2");
  if (s_flags.split.mode != SplitMode::kSequence) throw std::runtime_error("--folds splits by sequence; drop --split random");
  const double t0 = Now();
  Protocol p = CutProtocol(s_flags);
  const TrainSettings s = ResolveInputs(s_flags, p.test_windows, out);
  FoldSequences(p.test_windows, s.folds, s.split.seed);  // too few sequences: refused before any directory
  formats::EnsureDirectory(s.out);
  const std::string run_path = (fs::path(s.out) / "run.json").string();
  if (fs::exists(run_path) && !s.overwrite) {
    throw std::runtime_error(s.out + ": already holds a training run (run.json); pass --overwrite to replace it "
                             "(--resume is not supported with --folds)");
  }
  const Json settings = SettingsToJson(s);
  std::vector<RepeatOutcome> reps;
  for (uint32_t r = 0; r < s.repeats; ++r) reps.push_back(RunRepeat(s, p, r, settings, out));
  const Pooled& first = reps.front().pooled;
  std::vector<CrossValRepeat> views;
  for (const auto& r : reps) views.push_back({&r.pooled.preds, &r.table});
  std::vector<std::string> cluster;
  for (const Window& w : p.test_windows) cluster.push_back(w.sequence);
  Json table = reps.front().table;
  table["methods_from_repeat"] = 1;
  if (s.repeats > 1) {
    table["repeats"] = Json::array();
    for (const auto& r : reps) table["repeats"].push_back(r.table);
  }
  table["summary_over_repeats"] = SummaryOverRepeats(views, first.truth, cluster, s);
  table["ridge_lambda"] = RidgeLambdas(reps);
  const Json tracks = {{"path", fs::absolute(s.tracks).string()}, {"sha256", p.sha}};
  const Json split = {{"mode", "folds"}, {"folds", s.folds}, {"repeats", s.repeats}, {"val_fraction", s.split.val_fraction}};
  const Json counts = {{"tracks", p.counts.tracks}, {"runs", p.counts.runs}, {"windows", p.counts.windows},
                       {"test", first.truth.rows()}, {"skipped_failed_tracks", p.counts.skipped_failed_tracks}};
  Json report = ReportHead(tracks, s.split.seed, settings, split, counts, s.alpha, s.beta, s.cnn.report_block);
  for (const auto& [name, e] : first.results) report["methods"][name] = MethodJson(e);
  FinishReport(&report, first.results);
  SetRanking(&report, table);
  report["crossval"] = table;
  report["per_sequence"] = PerSequenceTable(views, first.truth, cluster);
  report["per_horizon"] = PerHorizonCurves(views, first.truth);
  report["folds"] = reps.front().per_fold;
  if (s.repeats > 1) {
    report["repeats"] = Json::array();
    for (const auto& r : reps) {
      Json rj = r.info;
      rj["folds"] = r.per_fold;
      report["repeats"].push_back(rj);
    }
  }
  report["wall_seconds"] = Now() - t0;
  WriteRunJson(s, run_path, tracks, settings, p.sha, reps);
  std::vector<std::string> written;
  if (s.plots) {
    PlotErrorVsHorizon(s.out, report, &written);
    PlotPerHorizon(s.out, report.at("per_horizon"), &written);
    PlotPerSequence(s.out, report.at("per_sequence"), &written);
  }
  SaveReport(s.out, written, &report, out);
  const std::string title = "Cross-validation (" + std::to_string(s.folds) + " folds by sequence, pooled out-of-fold "
                            "test windows" + (s.repeats > 1 ? ", repeat 1 of " + std::to_string(s.repeats) : "") + ")";
  PrintIntervalTable(table, out, title);
  PrintRepeatSummary(table.at("summary_over_repeats"), report.at("per_sequence"), out);
  PrintRidgeNote(table.at("ridge_lambda"), out);
  out << "wall time " << FormatDuration(Now() - t0) << "\n";
  return report;
}

}  // namespace trajcast::train
