#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <ostream>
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
  char buf[512];
  std::snprintf(buf, sizeof buf, "%-26s %-26s %-22s %-22s %-24s %-22s %s\n", "method", "MSE px^2", "ADE px", "FDE px",
                "ADE - Kalman px", "ADE / CV", "");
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
    std::snprintf(buf, sizeof buf, "%-26s %-26s %-22s %-22s %-24s %-22s %s\n", name.c_str(), cell(m.at("mse"), 0).c_str(),
                  cell(m.at("ade"), 2).c_str(), cell(m.at("fde"), 1).c_str(), vs.c_str(), ratio.c_str(), mark.c_str());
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
                     {"ridge_lambda", f.baselines.ridge.lambda}, {"smoothed_cv_span", f.baselines.smoothed_cv_span},
                     {"smoothed_ca_span", f.baselines.smoothed_ca_span}};
  return fj;
}

// The folds' test windows stacked: every window of the data set is a test window once.
struct Pooled {
  Matrix truth;
  std::map<std::string, Matrix> preds;       // the methods every fold has
  std::map<std::string, Evaluated> results;  // their metrics on the pooled windows
};

Pooled Pool(const std::map<std::string, std::vector<Matrix>>& preds, const std::vector<Matrix>& truths, uint32_t folds,
            uint32_t block) {
  Eigen::Index rows = 0;
  for (const auto& t : truths) rows += t.rows();
  auto stack = [&](const std::vector<Matrix>& parts) {
    Matrix m(rows, truths.front().cols());
    Eigen::Index r = 0;
    for (const auto& part : parts) {
      m.middleRows(r, part.rows()) = part;
      r += part.rows();
    }
    return m;
  };
  Pooled p;
  p.truth = stack(truths);
  for (const auto& [name, parts] : preds) {
    if (parts.size() != folds) continue;
    p.preds[name] = stack(parts);
    Evaluated e;
    e.pred = p.preds[name];
    e.metrics = ComputeMetrics(e.pred, p.truth, block);
    p.results[name] = std::move(e);
  }
  return p;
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
  const auto folds = FoldSequences(p.test_windows, s.folds, s.split.seed);
  formats::EnsureDirectory(s.out);
  const std::string run_path = (fs::path(s.out) / "run.json").string();
  if (fs::exists(run_path) && !s.overwrite) {
    throw std::runtime_error(s.out + ": already holds a training run (run.json); pass --overwrite to replace it "
                             "(--resume is not supported with --folds)");
  }
  SplitOptions so = s.split;
  so.alpha = s.alpha;
  const Json settings = SettingsToJson(s);
  std::map<std::string, std::vector<Matrix>> preds;  // per method, per fold
  std::vector<Matrix> truths;
  std::vector<std::string> cluster;
  Json per_fold = Json::array();
  for (uint32_t k = 0; k < s.folds; ++k) {
    const Split split = FoldSplit(p.test_windows, folds, k, so);
    const PartData d = MakePartData(s, p, split);
    out << "fold " << k + 1 << "/" << s.folds << ": train " << d.data.train_past.rows() << " windows ("
        << split.train_sequences.size() << " sequences), val " << d.data.val_past.rows() << " ("
        << split.val_sequences.size() << "), test " << d.test_past.rows() << " (" << split.test_sequences.size()
        << "), validation motion ratio " << split.val_motion_ratio << "\n";
    const std::string dir = (fs::path(s.out) / ("fold" + std::to_string(k + 1))).string();
    formats::EnsureDirectory(dir);
    const Json run_info = {{"settings", settings}, {"fingerprint", Fingerprint(settings, p.sha)}, {"fold", k + 1},
                           {"tracks_sha256", p.sha}, {"tool_version", kToolVersion}};
    const FoldOutcome f = FitAndScore(s, d, dir, run_info, out);
    for (const auto& [name, e] : f.results) preds[name].push_back(e.pred);
    truths.push_back(d.test_future);
    for (size_t i : split.test) cluster.push_back(p.test_windows[i].sequence);
    per_fold.push_back(FoldJson(k, split, d, f));
  }
  const Pooled pooled = Pool(preds, truths, s.folds, s.cnn.report_block);
  const Json table = IntervalTable(pooled.preds, pooled.truth, cluster, s.bootstrap, s.split.seed);
  const Json tracks = {{"path", fs::absolute(s.tracks).string()}, {"sha256", p.sha}};
  const Json split = {{"mode", "folds"}, {"folds", s.folds}, {"val_fraction", s.split.val_fraction}};
  const Json counts = {{"tracks", p.counts.tracks}, {"runs", p.counts.runs}, {"windows", p.counts.windows},
                       {"test", pooled.truth.rows()}, {"skipped_failed_tracks", p.counts.skipped_failed_tracks}};
  Json report = ReportHead(tracks, s.split.seed, settings, split, counts, s.alpha, s.beta, s.cnn.report_block);
  for (const auto& [name, e] : pooled.results) report["methods"][name] = MethodJson(e);
  FinishReport(&report, pooled.results);
  report["crossval"] = table;
  report["folds"] = per_fold;
  report["wall_seconds"] = Now() - t0;
  Json run = {{"format", "trajcast-run"}, {"version", 1}, {"tool_version", kToolVersion}, {"created_utc", UtcNow()},
              {"tracks", tracks}, {"settings", settings}, {"fingerprint", Fingerprint(settings, p.sha)},
              {"folds", per_fold}};
  for (auto& f : run["folds"]) f.erase("methods");
  formats::WriteFileAtomically(run_path, run.dump(1));
  std::vector<std::string> written;
  if (s.plots) PlotErrorVsHorizon(s.out, report, &written);
  SaveReport(s.out, written, &report, out);
  PrintIntervalTable(table, out, "Cross-validation (" + std::to_string(s.folds) + " folds by sequence, pooled out-of-fold test windows)");
  out << "wall time " << FormatDuration(Now() - t0) << "\n";
  return report;
}

}  // namespace trajcast::train
