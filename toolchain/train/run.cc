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
#include <limits>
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
  d.data.train_box = BoxSteps(tw, d.train_idx, 0, s.alpha);
  d.data.val_box = BoxSteps(tw, d.val_idx, 0, s.alpha);
  d.test_box = BoxSteps(p.test_windows, d.test_idx, 0, s.alpha);
  // The paper's row trains on its own protocol's windows: stride beta, the same sequences.
  d.paper.train_past = Steps(p.test_windows, split.train, 0, s.alpha);
  d.paper.train_future = Steps(p.test_windows, split.train, s.alpha, horizon);
  d.paper.val_past = Steps(p.test_windows, split.val, 0, s.alpha);
  d.paper.val_future = Steps(p.test_windows, split.val, s.alpha, horizon);
  d.paper.train_box = BoxSteps(p.test_windows, split.train, 0, s.alpha);
  d.paper.val_box = BoxSteps(p.test_windows, split.val, 0, s.alpha);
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
  if (s.cnn.box_inputs) info["test_box"] = MatrixToJson(d.test_box);
  ProgressBar bar;
  struct Job {
    std::string name;
    CnnStrategy strategy;
    CnnTrainOptions options;
    const TrainData* data;
  };
  std::vector<Job> jobs;
  for (CnnStrategy st : s.strategies) {  // under --inputs auto the iterative rollout stays on (x, y)
    jobs.push_back({MethodName(st), st, s.cnn, &d.data});
    if (st == CnnStrategy::kIterative) jobs.back().options.box_inputs = false;
  }
  if (s.paper_row && s.config != "paper") {
    CnnTrainOptions paper = PaperCnnOptions(s.cnn);
    paper.epochs = std::min(paper.epochs, s.paper_epochs);
    jobs.push_back({"cnn_joint_paper", CnnStrategy::kJoint, paper, &d.paper});
  }
  // Trains one network set to `path`, stores its test metrics in the checkpoint header.
  struct Trained {
    CnnTrainResult r;
    Json header;
    Matrix pred;
    double eval_seconds = 0;
  };
  auto train_one = [&](const Job& job, const CnnTrainOptions& options, const std::string& path) {
    Trained t;
    t.r = TrainCnn(job.strategy, options, *job.data, path, info, s.resume,
                   s.progress ? ProgressFn([&bar](const ProgressInfo& pi) { bar(pi); }) : ProgressFn());
    if (s.progress) bar.Finish();
    const double te = Now();
    t.pred = t.r.best.Predict(d.test_past, d.test_box);
    t.eval_seconds = Now() - te;
    t.header = t.r.header;
    t.header["test_metrics"] = MetricsToJson(ComputeMetrics(t.pred, d.test_future, block));
    t.header["train_seconds_total"] = t.r.header.value("train_seconds_total", 0.0) + t.r.seconds;
    UpdateCheckpointHeader(path, t.header);
    return t;
  };
  auto training_json = [](const Trained& t, const TrainData& data) {
    return Json{{"seconds_this_invocation", t.r.seconds}, {"seconds_total", t.header["train_seconds_total"]},
                {"resumed", t.r.resumed}, {"epochs_done", t.header.at("epochs_done")},
                {"test_eval_seconds", t.eval_seconds}, {"networks", CheckpointHistorySummary(t.header)},
                {"parameters_per_network", t.r.best.nets.at(0).num_parameters()},
                {"training_windows", data.train_past.rows()}};
  };
  auto report_line = [&](const std::string& name, const std::string& label, double seconds, const TrainData& data) {
    out << name << label << ": trained in " << FormatDuration(seconds) << " on " << data.train_past.rows()
        << " windows, test MSE " << std::fixed << std::setprecision(1) << f.results[name].metrics.mse
        << " px^2, ADE " << std::setprecision(2) << f.results[name].metrics.ade << " px\n";
    out.unsetf(std::ios::fixed);
  };
  for (const Job& job : jobs) {
    const std::string path = (fs::path(dir) / (job.name + ".ckpt")).string();
    const bool ensemble = s.ensemble > 1 && job.name == MethodName(job.strategy);
    if (!ensemble) {
      Trained t = train_one(job, job.options, path);
      Evaluated e;
      e.pred = std::move(t.pred);
      e.metrics = ComputeMetrics(e.pred, d.test_future, block);
      e.seconds = t.r.seconds;
      if (job.name == MethodName(job.strategy)) f.headers[StrategyName(job.strategy)] = t.header;
      f.training[job.name] = training_json(t, *job.data);
      f.results[job.name] = std::move(e);
      report_line(job.name, "", t.r.seconds, *job.data);
      continue;
    }
    // --ensemble N: members with seeds seed, seed+1, ...; the method is their mean forecast,
    // the best-validation member is cnn_<s>.ckpt (what export writes) and its own row.
    Matrix sum = Matrix::Zero(d.test_past.rows(), d.test_future.cols());
    double seconds = 0, best_val = std::numeric_limits<double>::infinity();
    size_t best = 0;
    std::vector<Trained> members;
    Json member_json = Json::array();
    for (uint32_t m = 0; m < s.ensemble; ++m) {
      CnnTrainOptions o = job.options;
      o.seed = job.options.seed + m;
      const std::string mpath = (fs::path(dir) / (job.name + ".member" + std::to_string(m + 1) + ".ckpt")).string();
      Trained t = train_one(job, o, mpath);
      const Matrix val_pred = t.r.best.Predict(job.data->val_past, job.data->val_box);
      const double val_mse = ComputeMetrics(val_pred, job.data->val_future, block).mse;
      sum += t.pred;
      seconds += t.r.seconds;
      if (val_mse < best_val) {
        best_val = val_mse;
        best = m;
      }
      member_json.push_back({{"member", m + 1}, {"seed", o.seed}, {"val_mse", val_mse},
                             {"test_mse", t.header["test_metrics"]["mse"]}, {"test_ade", t.header["test_metrics"]["ade"]},
                             {"seconds", t.r.seconds}});
      members.push_back(std::move(t));
    }
    const std::string best_path =
        (fs::path(dir) / (job.name + ".member" + std::to_string(best + 1) + ".ckpt")).string();
    formats::WriteFileAtomically(path, formats::ReadFileBytes(best_path));
    Trained& b = members[best];
    Evaluated single;
    single.pred = b.pred;
    single.metrics = ComputeMetrics(single.pred, d.test_future, block);
    single.seconds = b.r.seconds;
    const std::string single_name = job.name + "_best_member";
    f.training[single_name] = training_json(b, *job.data);
    f.training[single_name]["member"] = best + 1;
    f.results[single_name] = std::move(single);
    f.headers[StrategyName(job.strategy)] = b.header;
    Evaluated e;
    e.pred = sum / static_cast<float>(s.ensemble);
    e.metrics = ComputeMetrics(e.pred, d.test_future, block);
    e.seconds = seconds;
    f.training[job.name] = {{"ensemble", s.ensemble}, {"best_member", best + 1}, {"members", member_json},
                            {"seconds_total", seconds}, {"training_windows", job.data->train_past.rows()},
                            {"exported_by_export", single_name}};
    f.results[job.name] = std::move(e);
    report_line(job.name, " (mean of " + std::to_string(s.ensemble) + " seeds)", seconds, *job.data);
    report_line(single_name, " (member " + std::to_string(best + 1) + ")", b.r.seconds, *job.data);
  }
  return f;
}

}  // namespace internal

Json RunTrain(const TrainSettings& s_flags, std::ostream& out) {
  if (s_flags.folds >= 2) return RunCrossVal(s_flags, out);
  ValidateSettings(s_flags);
  const double t0 = Now();
  const Protocol p = CutProtocol(s_flags);
  const TrainSettings s = ResolveInputs(s_flags, p.test_windows, out);
  const std::string& sha = p.sha;
  const WindowCounts& counts = p.counts;
  SplitOptions so = s.split;
  so.alpha = s.alpha;
  const Split split = SplitWindows(p.test_windows, so);
  const Json settings = SettingsToJson(s);
  const Json fingerprint = Fingerprint(settings, sha);

  // The run directory: refuse to mix runs.
  formats::EnsureDirectory(s.out);
  formats::RemoveStaleTemporaries(s.out);  // what a killed earlier run left half-written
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

namespace {

// Every method saved in `dir` (baselines.json, cnn_*.ckpt; an ensemble's members
// cnn_<s>.member<k>.ckpt give cnn_<s> as their mean and cnn_<s>.ckpt is cnn_<s>_best_member)
// forecast on `past`.
// box: the windows' (w, h); has_boxes false (tracks without box sizes) refuses a box model.
std::map<std::string, Evaluated> PredictSaved(const std::string& dir, uint32_t alpha, uint32_t beta, const Matrix& past,
                                              const Matrix& box, bool has_boxes, const Matrix& future, uint32_t block) {
  std::map<std::string, Evaluated> results;
  const std::string baselines_path = (fs::path(dir) / "baselines.json").string();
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
  auto predict = [&](const std::string& path) {
    const CnnCheckpoint ck = LoadCheckpoint(path);
    if (ck.best.alpha != alpha || ck.best.beta != beta) throw std::runtime_error(path + ": alpha/beta differ from run.json");
    if (ck.best.box_inputs() && !has_boxes) {
      throw std::runtime_error(path + ": takes box sizes as inputs (--inputs xywh), but the tracks carry none (w = h = 0)");
    }
    return ck.best.Predict(past, box);
  };
  std::vector<std::string> names;
  for (CnnStrategy st : {CnnStrategy::kJoint, CnnStrategy::kIndependent, CnnStrategy::kIterative}) {
    names.push_back(MethodName(st));
  }
  names.push_back("cnn_joint_paper");
  for (const auto& method : names) {
    const std::string path = (fs::path(dir) / (method + ".ckpt")).string();
    std::vector<std::string> members;
    for (uint32_t k = 1;; ++k) {
      const std::string m = (fs::path(dir) / (method + ".member" + std::to_string(k) + ".ckpt")).string();
      if (!fs::exists(m)) break;
      members.push_back(m);
    }
    const double t = Now();
    if (!members.empty()) {
      Evaluated e;
      e.pred = Matrix::Zero(past.rows(), future.cols());
      for (const auto& m : members) e.pred += predict(m);
      e.pred /= static_cast<float>(members.size());
      e.metrics = ComputeMetrics(e.pred, future, block);
      e.seconds = Now() - t;
      results[method] = std::move(e);
    }
    if (!fs::exists(path)) continue;
    const double t1 = Now();
    Evaluated e;
    e.pred = predict(path);
    e.metrics = ComputeMetrics(e.pred, future, block);
    e.seconds = Now() - t1;
    results[members.empty() ? method : method + "_best_member"] = std::move(e);
  }
  return results;
}

}  // namespace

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
  const Matrix box = BoxSteps(windows, all, 0, alpha);
  const bool has_boxes = WindowsCarryBoxes(windows);
  std::vector<std::string> cluster;
  for (const auto& w : windows) cluster.push_back(w.sequence);

  // A --folds run: every fold's models forecast every window. A method's error on a window is
  // the mean over the K fold models (rows stacked K times, so ComputeMetrics and the cluster
  // bootstrap over sequences see each window's K forecasts together): the expected error of a
  // model trained by this procedure on (K-1)/K of the training data; "folds" lists each fold's own.
  const bool folded = run.contains("folds") && run.at("folds").is_array() && !run.at("folds").empty();
  std::map<std::string, Evaluated> results;
  std::map<std::string, Matrix> preds;
  Json fold_json = Json::array();
  Matrix truth = future;
  std::vector<std::string> stacked_cluster = cluster;
  if (!folded) {
    results = PredictSaved(run_dir, alpha, beta, past, box, has_boxes, future, block);
    for (const auto& [name, e] : results) preds[name] = e.pred;
  } else {
    const size_t k_folds = run.at("folds").size();
    std::map<std::string, std::vector<Matrix>> parts;
    std::map<std::string, double> seconds;
    for (size_t k = 1; k <= k_folds; ++k) {
      const std::string dir = (fs::path(run_dir) / ("fold" + std::to_string(k))).string();
      if (!fs::is_directory(dir)) throw std::runtime_error(run_dir + ": run.json lists " + std::to_string(k_folds) +
                                                           " folds but " + dir + " is missing");
      const std::map<std::string, Evaluated> r = PredictSaved(dir, alpha, beta, past, box, has_boxes, future, block);
      Json fj = {{"fold", k}, {"methods", Json::object()}};
      for (const auto& [name, e] : r) {
        parts[name].push_back(e.pred);
        seconds[name] += e.seconds;
        fj["methods"][name] = MethodJson(e);
      }
      fold_json.push_back(fj);
    }
    const Eigen::Index n = future.rows();
    truth.resize(n * static_cast<Eigen::Index>(k_folds), future.cols());
    stacked_cluster.clear();
    for (size_t k = 0; k < k_folds; ++k) {
      truth.middleRows(static_cast<Eigen::Index>(k) * n, n) = future;
      stacked_cluster.insert(stacked_cluster.end(), cluster.begin(), cluster.end());
    }
    for (const auto& [name, ps] : parts) {
      if (ps.size() != k_folds) continue;  // a method some fold lacks is not scored
      Matrix m(truth.rows(), truth.cols());
      for (size_t k = 0; k < k_folds; ++k) m.middleRows(static_cast<Eigen::Index>(k) * n, n) = ps[k];
      Evaluated e;
      e.pred = m;
      e.metrics = ComputeMetrics(m, truth, block);
      e.metrics.windows = static_cast<size_t>(n);
      e.seconds = seconds[name];
      preds[name] = std::move(m);
      results[name] = std::move(e);
    }
  }
  if (results.empty()) throw std::runtime_error(run_dir + ": holds no fitted method");
  std::set<std::string> seqs;
  for (const auto& w : windows) seqs.insert(w.sequence);
  Json report = {{"format", "trajcast-report"}, {"version", 1}, {"tool_version", kToolVersion},
                 {"created_utc", UtcNow()},
                 {"tracks", {{"path", fs::absolute(tracks_path).string()}, {"sha256", host::Sha256Hex(text)}}},
                 {"run", fs::absolute(run_dir).string()}, {"seed", settings.at("seed")}, {"settings", settings},
                 {"split", {{"mode", folded ? "eval_folds" : "eval"},
                            {"test_sequences", std::vector<std::string>(seqs.begin(), seqs.end())}}},
                 {"counts", {{"tracks", counts.tracks}, {"runs", counts.runs}, {"windows", counts.windows},
                             {"train", 0}, {"val", 0}, {"test", windows.size()},
                             {"skipped_failed_tracks", counts.skipped_failed_tracks}}},
                 {"horizon_block", block}, {"blocks", BlockLabels(alpha, beta - alpha, block)},
                 {"alpha", alpha}, {"beta", beta}};
  report["methods"] = Json::object();
  for (const auto& [name, e] : results) report["methods"][name] = MethodJson(e);
  FinishReport(&report, results);
  Json table = IntervalTable(preds, truth, stacked_cluster, 2000, settings.at("seed").get<uint64_t>());
  if (folded) {
    table["windows"] = windows.size();
    table["models_per_window"] = fold_json.size();
    table["note"] = "each window's error is the mean over the folds' models";
    report["folds"] = fold_json;
  }
  report["intervals"] = table;
  formats::EnsureDirectory(out_dir);
  std::vector<std::string> written;
  if (plots) PlotErrorVsHorizon(out_dir, report, &written);
  report["plots"] = Json::array();
  for (const auto& p : written) report["plots"].push_back(fs::path(p).filename().string());
  formats::WriteFileAtomically((fs::path(out_dir) / "report.json").string(), report.dump(1));
  PrintTables(report, out);
  PrintIntervalTable(table, out, folded ? "Evaluation windows (mean over the " + std::to_string(fold_json.size()) +
                                              " fold models)"
                                        : "Evaluation windows");
  return report;
}

}  // namespace trajcast::train
