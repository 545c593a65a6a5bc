#include "toolchain/train/run.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "formats/atomic_file.h"
#include "formats/tracks_csv.h"
#include "toolchain/train/baselines.h"
#include "toolchain/train/run_internal.h"
#include "host/sha256.h"
#include "host/version.h"

namespace trajcast::train {
namespace internal {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string FormatDuration(double s) {
  if (s < 0 || !std::isfinite(s)) return "--";
  const long t = std::lround(s);
  char buf[32];
  if (t >= 3600) {
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  } else if (t >= 60) {
    std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%lds", t);
  }
  return buf;
}

}  // namespace internal

namespace {

using namespace internal;  // NOLINT: the run's shared pieces (run_internal.h)
namespace fs = std::filesystem;

// The progress bar on stderr: redrawn in place on a terminal, one line per epoch otherwise.
class ProgressBar {
 public:
  ProgressBar() : tty_(isatty(STDERR_FILENO) != 0) {}
  void operator()(const ProgressInfo& p) {
    const double frac = p.batches ? static_cast<double>(p.batch) / static_cast<double>(p.batches) : 1.0;
    const int width = 24, filled = static_cast<int>(frac * width);
    std::string bar(static_cast<size_t>(filled), '=');
    bar += std::string(static_cast<size_t>(width - filled), ' ');
    char val[48] = "";
    if (p.last_val_mse >= 0) std::snprintf(val, sizeof val, " val %.1f px^2", p.last_val_mse);
    char line[256];
    std::snprintf(line, sizeof line, "%-11s epoch %3u/%-3u [%s] loss %.5f%s ETA %s", p.label.c_str(), p.epoch,
                  p.epochs, bar.c_str(), p.running_loss, val, FormatDuration(p.eta_seconds).c_str());
    if (tty_) {
      std::fprintf(stderr, "\r%-110s", line);
      if (p.epoch_done && p.epoch == p.epochs) std::fprintf(stderr, "\n");
    } else if (p.epoch_done) {
      std::fprintf(stderr, "%s\n", line);
    }
    std::fflush(stderr);
  }
  void Finish() {
    if (tty_) std::fprintf(stderr, "\n");
  }

 private:
  bool tty_;
};

std::string ReadText(const std::string& path) {
  const std::vector<uint8_t> bytes = formats::ReadFileBytes(path);
  return std::string(bytes.begin(), bytes.end());
}

Json ReadJson(const std::string& path) {
  const std::string text = ReadText(path);
  try {
    return Json::parse(text);
  } catch (const Json::exception& e) {
    throw std::runtime_error(path + ": not valid JSON: " + e.what());
  }
}

std::string MethodName(CnnStrategy s) { return std::string("cnn_") + StrategyName(s); }

std::string CheckpointPath(const std::string& dir, CnnStrategy s) {
  return (fs::path(dir) / (MethodName(s) + ".ckpt")).string();
}

Json MatrixToJson(const Matrix& m) {
  return {{"rows", m.rows()}, {"cols", m.cols()}, {"data", std::vector<float>(m.data(), m.data() + m.size())}};
}

Json CheckpointHistorySummary(const Json& header) {
  Json nets = Json::array();
  for (const auto& n : header.at("nets")) {
    nets.push_back({{"first_step", n.at("first_step")}, {"output_steps", n.at("output_steps")},
                    {"best_epoch", n.at("best_epoch")}, {"best_val_mse", n.at("best_val_mse")},
                    {"epochs_run", n.at("history").size()}, {"stopped_early", n.at("stopped")}});
  }
  return nets;
}

}  // namespace


namespace internal {

Protocol CutProtocol(const TrainSettings& s) {
  Protocol p;
  const std::string text = ReadText(s.tracks);
  p.sha = host::Sha256Hex(text);
  const formats::TracksFile tracks = formats::ParseTracksCsv(text, s.tracks);
  // Test windows at stride beta whatever the training stride, so the test protocol is fixed.
  p.test_windows = CutWindows(tracks, s.alpha, s.beta, s.beta, &p.counts);
  if (p.test_windows.empty()) {
    throw std::runtime_error(s.tracks + ": no run of " + std::to_string(s.beta) + " consecutive frames (--beta)");
  }
  p.train_windows = s.stride == s.beta ? p.test_windows : CutWindows(tracks, s.alpha, s.beta, s.stride);
  return p;
}

PartData MakePartData(const TrainSettings& s, const Protocol& p, const Split& split) {
  PartData d;
  const uint32_t horizon = s.beta - s.alpha;
  d.test_idx = split.test;
  if (s.split.mode == SplitMode::kRandom) {
    d.train_idx = split.train;  // stride == beta (ValidateSettings): same windows
    d.val_idx = split.val;
  } else {
    d.train_idx = WindowsOfSequences(p.train_windows, split.train_sequences);
    d.val_idx = WindowsOfSequences(p.train_windows, split.val_sequences);
  }
  const std::vector<Window>& tw = s.split.mode == SplitMode::kRandom ? p.test_windows : p.train_windows;
  d.data.train_past = Steps(tw, d.train_idx, 0, s.alpha);
  d.data.train_future = Steps(tw, d.train_idx, s.alpha, horizon);
  d.data.val_past = Steps(tw, d.val_idx, 0, s.alpha);
  d.data.val_future = Steps(tw, d.val_idx, s.alpha, horizon);
  d.test_past = Steps(p.test_windows, d.test_idx, 0, s.alpha);
  d.test_future = Steps(p.test_windows, d.test_idx, s.alpha, horizon);
  // The paper's row trains on its own protocol's windows: stride beta, the same sequences.
  d.paper.train_past = Steps(p.test_windows, split.train, 0, s.alpha);
  d.paper.train_future = Steps(p.test_windows, split.train, s.alpha, horizon);
  d.paper.val_past = Steps(p.test_windows, split.val, 0, s.alpha);
  d.paper.val_future = Steps(p.test_windows, split.val, s.alpha, horizon);
  return d;
}

FoldOutcome FitAndScore(const TrainSettings& s, const PartData& d, const std::string& dir, const Json& run_info,
                        std::ostream& out) {
  FoldOutcome f;
  const uint32_t block = s.cnn.report_block;
  f.baselines.Fit(d.data.train_past, d.data.train_future, s.cnn.relative, d.data.val_past, d.data.val_future);
  formats::WriteFileAtomically((fs::path(dir) / "baselines.json").string(), f.baselines.ToJson().dump());
  for (const auto& name : Baselines::Names()) {
    const double tb = Now();
    Evaluated e;
    e.pred = f.baselines.Predict(name, d.test_past);
    e.metrics = ComputeMetrics(e.pred, d.test_future, block);
    e.seconds = Now() - tb;
    if (name == "linear_regression") e.seconds += f.baselines.fit_seconds_linear;
    if (name == "decision_tree") e.seconds += f.baselines.fit_seconds_tree;
    if (name == "kalman") e.seconds += f.baselines.fit_seconds_kalman;
    if (name == "ridge_cv_residual") e.seconds += f.baselines.fit_seconds_ridge;
    f.results[name] = std::move(e);
  }
  Json info = run_info;
  info["test_past"] = MatrixToJson(d.test_past);
  ProgressBar bar;
  struct Job {
    std::string name;
    CnnStrategy strategy;
    CnnTrainOptions options;
    const TrainData* data;
  };
  std::vector<Job> jobs;
  for (CnnStrategy st : s.strategies) jobs.push_back({MethodName(st), st, s.cnn, &d.data});
  if (s.paper_row && s.config != "paper") jobs.push_back({"cnn_joint_paper", CnnStrategy::kJoint, PaperCnnOptions(s.cnn), &d.paper});
  for (const Job& job : jobs) {
    const std::string path = (fs::path(dir) / (job.name + ".ckpt")).string();
    CnnTrainResult r = TrainCnn(job.strategy, job.options, *job.data, path, info, s.resume,
                                s.progress ? ProgressFn([&bar](const ProgressInfo& pi) { bar(pi); }) : ProgressFn());
    if (s.progress) bar.Finish();
    Evaluated e;
    const double te = Now();
    e.pred = r.best.Predict(d.test_past);
    e.metrics = ComputeMetrics(e.pred, d.test_future, block);
    e.seconds = r.seconds;
    const double eval_seconds = Now() - te;
    // Store the test metrics in the checkpoint (the exporter copies them into the provenance).
    Json header = r.header;
    header["test_metrics"] = MetricsToJson(e.metrics);
    header["train_seconds_total"] = r.header.value("train_seconds_total", 0.0) + r.seconds;
    UpdateCheckpointHeader(path, header);
    if (job.name == MethodName(job.strategy)) f.headers[StrategyName(job.strategy)] = header;
    f.training[job.name] = {{"seconds_this_invocation", r.seconds}, {"seconds_total", header["train_seconds_total"]},
                            {"resumed", r.resumed}, {"epochs_done", header.at("epochs_done")},
                            {"test_eval_seconds", eval_seconds}, {"networks", CheckpointHistorySummary(header)},
                            {"parameters_per_network", r.best.nets.at(0).num_parameters()},
                            {"training_windows", job.data->train_past.rows()}};
    f.results[job.name] = std::move(e);
    out << job.name << ": trained in " << FormatDuration(r.seconds) << " on " << job.data->train_past.rows()
        << " windows, test MSE " << std::fixed << std::setprecision(1) << f.results[job.name].metrics.mse
        << " px^2, ADE " << std::setprecision(2) << f.results[job.name].metrics.ade << " px\n";
    out.unsetf(std::ios::fixed);
  }
  return f;
}

}  // namespace internal

Json RunTrain(const TrainSettings& s, std::ostream& out) {
  if (s.folds >= 2) return RunCrossVal(s, out);
  ValidateSettings(s);
  const double t0 = Now();
  const Protocol p = CutProtocol(s);
  const std::string& sha = p.sha;
  const WindowCounts& counts = p.counts;
  SplitOptions so = s.split;
  so.alpha = s.alpha;
  const Split split = SplitWindows(p.test_windows, so);
  const Json settings = SettingsToJson(s);
  const Json fingerprint = Fingerprint(settings, sha);

  // The run directory: refuse to mix runs.
  formats::EnsureDirectory(s.out);
  const std::string run_path = (fs::path(s.out) / "run.json").string();
  if (fs::exists(run_path)) {
    if (s.resume) {
      const Json old = ReadJson(run_path);
      if (old.value("fingerprint", Json()) != fingerprint) {
        throw std::runtime_error(s.out + ": holds a run with other data or settings; --resume needs the same "
                                 "tracks and flags (only --epochs, --patience, --threads, --strategy may change)");
      }
    } else if (!s.overwrite) {
      throw std::runtime_error(s.out + ": already holds a training run (run.json); pass --resume to continue it "
                               "or --overwrite to replace it");
    }
  }
  const PartData d = MakePartData(s, p, split);
  const std::vector<Window>& tw = s.split.mode == SplitMode::kRandom ? p.test_windows : p.train_windows;
  Json window_ids = Json::array();
  for (size_t i : d.train_idx) window_ids.push_back({tw[i].sequence, tw[i].track_id, tw[i].first_frame, "train"});
  for (size_t i : d.val_idx) window_ids.push_back({tw[i].sequence, tw[i].track_id, tw[i].first_frame, "val"});
  for (size_t i : d.test_idx) {
    const Window& w = p.test_windows[i];
    window_ids.push_back({w.sequence, w.track_id, w.first_frame, "test"});
  }
  Json split_json = {{"mode", settings.at("split")},
                     {"test_fraction", s.split.test_fraction},
                     {"val_fraction", s.split.val_fraction},
                     {"val_motion_ratio", std::isfinite(split.val_motion_ratio) ? Json(split.val_motion_ratio) : Json()},
                     {"test_stride", s.beta},
                     {"train_stride", s.stride},
                     {"train_sequences", split.train_sequences},
                     {"val_sequences", split.val_sequences},
                     {"test_sequences", split.test_sequences}};
  Json counts_json = {{"tracks", counts.tracks}, {"runs", counts.runs}, {"windows", counts.windows},
                      {"train", d.train_idx.size()}, {"val", d.val_idx.size()}, {"test", d.test_idx.size()},
                      {"skipped_failed_tracks", counts.skipped_failed_tracks}};
  Json run = {{"format", "trajcast-run"}, {"version", 1}, {"tool_version", kToolVersion},
              {"created_utc", UtcNow()}, {"tracks", {{"path", fs::absolute(s.tracks).string()}, {"sha256", sha}}},
              {"settings", settings}, {"fingerprint", fingerprint}, {"split", split_json},
              {"counts", counts_json}, {"windows", {{"columns", {"sequence", "track_id", "first_frame", "part"}},
                                                   {"rows", window_ids}}}};
  formats::WriteFileAtomically(run_path, run.dump(1));

  out << "windows: " << counts.windows << " at stride " << s.beta << " from " << counts.runs << " runs of "
      << counts.tracks << " tracks; train " << d.train_idx.size() << " and val " << d.val_idx.size()
      << " at stride " << s.stride << ", test " << d.test_idx.size() << " at stride " << s.beta << " (split "
      << settings.at("split").get<std::string>() << ", seed " << s.split.seed << ")\n";
  const uint32_t horizon = s.beta - s.alpha;
  const uint32_t block = s.cnn.report_block;
  uint64_t sample_state = s.split.seed ^ 0x5A5A5A5Aull;  // the Fig. 3 window
  const size_t sample = static_cast<size_t>(SplitMix64(&sample_state) % split.test.size());

  Json run_info = {{"settings", settings}, {"fingerprint", fingerprint}, {"tracks_sha256", sha},
                   {"tool_version", kToolVersion}};
  const FoldOutcome f = FitAndScore(s, d, s.out, run_info, out);
  const std::map<std::string, Evaluated>& results = f.results;
  std::map<std::string, Matrix> sample_forecasts, preds;
  for (const auto& [name, e] : results) {
    sample_forecasts[name] = e.pred.row(static_cast<Eigen::Index>(sample));
    preds[name] = e.pred;
  }

  Json report = {{"format", "trajcast-report"}, {"version", 1}, {"tool_version", kToolVersion},
                 {"created_utc", UtcNow()}, {"tracks", run.at("tracks")}, {"seed", s.split.seed},
                 {"settings", settings}, {"split", split_json}, {"counts", counts_json},
                 {"horizon_block", block}, {"blocks", BlockLabels(s.alpha, horizon, block)},
                 {"alpha", s.alpha}, {"beta", s.beta}};
  report["methods"] = Json::object();
  for (const auto& [name, e] : results) {
    report["methods"][name] = MethodJson(e);
    if (f.training.count(name)) report["methods"][name]["training"] = f.training.at(name);
  }
  report["methods"]["decision_tree"]["leaves"] = f.baselines.tree.leaves();
  report["methods"]["decision_tree"]["depth"] = f.baselines.tree.depth();
  report["methods"]["kalman"]["q"] = f.baselines.kalman.q;
  report["methods"]["kalman"]["r"] = f.baselines.kalman.r;
  report["methods"]["ridge_cv_residual"]["lambda"] = f.baselines.ridge.lambda;
  report["methods"]["smoothed_cv"]["span"] = f.baselines.smoothed_cv_span;
  report["methods"]["smoothed_ca"]["span"] = f.baselines.smoothed_ca_span;
  FinishReport(&report, results);
  std::vector<std::string> cluster;
  for (size_t i : d.test_idx) cluster.push_back(p.test_windows[i].sequence);
  const Json table = IntervalTable(preds, d.test_future, cluster, s.bootstrap, s.split.seed);
  report["intervals"] = table;
  report["wall_seconds"] = Now() - t0;

  std::vector<std::string> written;
  if (s.plots) {
    for (const auto& [st, h] : f.headers) PlotLearning(s.out, st, h, &written);
    PlotStrategies(s.out, f.headers, &written);
    PlotErrorVsHorizon(s.out, report, &written);
    const Window& w = p.test_windows[split.test[sample]];
    PlotTrajectory(s.out, w, "sequence " + w.sequence + " track " + std::to_string(w.track_id) + " (test)", s.alpha,
                   sample_forecasts, &written);
  }
  report["plots"] = Json::array();
  for (const auto& path : written) report["plots"].push_back(fs::path(path).filename().string());
  formats::WriteFileAtomically((fs::path(s.out) / "report.json").string(), report.dump(1));
  PrintTables(report, out);
  PrintIntervalTable(table, out, "Test windows");
  return report;
}

Json RunEval(const std::string& tracks_path, const std::string& run_dir, const std::string& out_dir,
             std::ostream& out, bool plots) {
  const std::string run_path = (fs::path(run_dir) / "run.json").string();
  if (!fs::exists(run_path)) throw std::runtime_error(run_dir + ": not a training run (no run.json)");
  const Json run = ReadJson(run_path);
  const Json& settings = run.at("settings");
  const uint32_t alpha = settings.at("alpha"), beta = settings.at("beta");
  const uint32_t block = settings.at("report_block");
  const std::string text = ReadText(tracks_path);
  const formats::TracksFile tracks = formats::ParseTracksCsv(text, tracks_path);
  WindowCounts counts;
  // Scored the way train scores its test windows: stride beta.
  const std::vector<Window> windows = CutWindows(tracks, alpha, beta, beta, &counts);
  if (windows.empty()) throw std::runtime_error(tracks_path + ": no run of " + std::to_string(beta) + " consecutive frames");
  std::vector<size_t> all(windows.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  const Matrix past = Steps(windows, all, 0, alpha), future = Steps(windows, all, alpha, beta - alpha);
  std::map<std::string, Evaluated> results;
  const std::string baselines_path = (fs::path(run_dir) / "baselines.json").string();
  if (fs::exists(baselines_path)) {
    const Baselines b = Baselines::FromJson(ReadJson(baselines_path));
    if (b.alpha != alpha || b.horizon != beta - alpha) throw std::runtime_error(baselines_path + ": alpha/beta differ from run.json");
    for (const auto& name : Baselines::Names()) {
      const double t = Now();
      Evaluated e;
      e.pred = b.Predict(name, past);
      e.metrics = ComputeMetrics(e.pred, future, block);
      e.seconds = Now() - t;
      results[name] = std::move(e);
    }
  }
  std::vector<std::pair<std::string, std::string>> cnns;
  for (CnnStrategy st : {CnnStrategy::kJoint, CnnStrategy::kIndependent, CnnStrategy::kIterative}) {
    cnns.emplace_back(MethodName(st), CheckpointPath(run_dir, st));
  }
  cnns.emplace_back("cnn_joint_paper", (fs::path(run_dir) / "cnn_joint_paper.ckpt").string());
  for (const auto& [method, path] : cnns) {
    if (!fs::exists(path)) continue;
    const CnnCheckpoint ck = LoadCheckpoint(path);
    if (ck.best.alpha != alpha || ck.best.beta != beta) throw std::runtime_error(path + ": alpha/beta differ from run.json");
    const double t = Now();
    Evaluated e;
    e.pred = ck.best.Predict(past);
    e.metrics = ComputeMetrics(e.pred, future, block);
    e.seconds = Now() - t;
    results[method] = std::move(e);
  }
  if (results.empty()) throw std::runtime_error(run_dir + ": holds no fitted method");
  std::set<std::string> seqs;
  for (const auto& w : windows) seqs.insert(w.sequence);
  Json report = {{"format", "trajcast-report"}, {"version", 1}, {"tool_version", kToolVersion},
                 {"created_utc", UtcNow()},
                 {"tracks", {{"path", fs::absolute(tracks_path).string()}, {"sha256", host::Sha256Hex(text)}}},
                 {"run", fs::absolute(run_dir).string()}, {"seed", settings.at("seed")}, {"settings", settings},
                 {"split", {{"mode", "eval"}, {"test_sequences", std::vector<std::string>(seqs.begin(), seqs.end())}}},
                 {"counts", {{"tracks", counts.tracks}, {"runs", counts.runs}, {"windows", counts.windows},
                             {"train", 0}, {"val", 0}, {"test", windows.size()},
                             {"skipped_failed_tracks", counts.skipped_failed_tracks}}},
                 {"horizon_block", block}, {"blocks", BlockLabels(alpha, beta - alpha, block)},
                 {"alpha", alpha}, {"beta", beta}};
  report["methods"] = Json::object();
  for (const auto& [name, e] : results) report["methods"][name] = MethodJson(e);
  FinishReport(&report, results);
  std::map<std::string, Matrix> preds;
  for (const auto& [name, e] : results) preds[name] = e.pred;
  std::vector<std::string> cluster;
  for (const auto& w : windows) cluster.push_back(w.sequence);
  const Json table = IntervalTable(preds, future, cluster, 2000, settings.at("seed").get<uint64_t>());
  report["intervals"] = table;
  formats::EnsureDirectory(out_dir);
  std::vector<std::string> written;
  if (plots) PlotErrorVsHorizon(out_dir, report, &written);
  report["plots"] = Json::array();
  for (const auto& p : written) report["plots"].push_back(fs::path(p).filename().string());
  formats::WriteFileAtomically((fs::path(out_dir) / "report.json").string(), report.dump(1));
  PrintTables(report, out);
  PrintIntervalTable(table, out, "Evaluation windows");
  return report;
}

}  // namespace trajcast::train
