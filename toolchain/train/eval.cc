// RunEval (run.h): every method saved in a run directory scored on the windows of a tracks file.
#include <filesystem>
#include <ostream>
#include <set>
#include <stdexcept>

#include "formats/atomic_file.h"
#include "formats/tracks_csv.h"
#include "host/sha256.h"
#include "toolchain/train/baselines.h"
#include "toolchain/train/methods.h"
#include "toolchain/train/run.h"
#include "toolchain/train/run_internal.h"

namespace trajcast::train {
namespace {

using namespace internal;  // NOLINT: the run's shared pieces (run_internal.h)
namespace fs = std::filesystem;

// The windows of a tracks file, every one scored (at stride beta, as train scores its test windows).
struct EvalWindows {
  std::string sha;
  WindowCounts counts;
  std::vector<Window> windows;
  Matrix past, future, box;  // box: the windows' (w, h)
  bool has_boxes = false;    // false (tracks without box sizes) refuses a box model
  std::vector<std::string> cluster;  // each window's sequence
};

EvalWindows LoadWindows(const std::string& tracks_path, uint32_t alpha, uint32_t beta) {
  EvalWindows w;
  const std::string text = ReadText(tracks_path);
  w.sha = host::Sha256Hex(text);
  const formats::TracksFile tracks = formats::ParseTracksCsv(text, tracks_path);
  w.windows = CutWindows(tracks, alpha, beta, beta, &w.counts);
  if (w.windows.empty()) throw std::runtime_error(tracks_path + ": no run of " + std::to_string(beta) + " consecutive frames");
  std::vector<size_t> all(w.windows.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  w.past = Steps(w.windows, all, 0, alpha);
  w.future = Steps(w.windows, all, alpha, beta - alpha);
  w.box = BoxSteps(w.windows, all, 0, alpha);
  w.has_boxes = WindowsCarryBoxes(w.windows);
  for (const auto& win : w.windows) w.cluster.push_back(win.sequence);
  return w;
}

// The saved models of one directory (baselines.json, cnn_*.ckpt) forecasting the windows.
class SavedModels {
 public:
  SavedModels(const std::string& dir, uint32_t alpha, uint32_t beta, const EvalWindows& w, uint32_t block)
      : dir_(dir), alpha_(alpha), beta_(beta), w_(w), block_(block) {}

  // Every method saved: the baselines; each CNN method of the table from <name>.ckpt, or for an
  // ensemble from its members <name>.member<k>.ckpt (their mean), with <name>.ckpt then being
  // <name>_best_member.
  std::map<std::string, Evaluated> Predict() const {
    std::map<std::string, Evaluated> results;
    PredictBaselines(&results);
    for (const Method& cnn : Methods()) {
      if (cnn.kind == MethodKind::kCnn) PredictCnn(cnn.name, &results);
    }
    return results;
  }

 private:
  void PredictBaselines(std::map<std::string, Evaluated>* results) const {
    const std::string path = (fs::path(dir_) / "baselines.json").string();
    if (!fs::exists(path)) return;
    const Baselines b = Baselines::FromJson(ReadJson(path));
    if (b.alpha != alpha_ || b.horizon != beta_ - alpha_) throw std::runtime_error(path + ": alpha/beta differ from run.json");
    for (const auto& name : BaselineNames()) {
      const double t = Now();
      const Matrix pred = b.Predict(name, w_.past);
      (*results)[name] = Score(pred, t);
    }
  }

  void PredictCnn(const std::string& method, std::map<std::string, Evaluated>* results) const {
    const std::string path = (fs::path(dir_) / (method + ".ckpt")).string();
    std::vector<std::string> members;
    for (uint32_t k = 1;; ++k) {
      const std::string m = (fs::path(dir_) / (method + ".member" + std::to_string(k) + ".ckpt")).string();
      if (!fs::exists(m)) break;
      members.push_back(m);
    }
    const double t = Now();
    if (!members.empty()) {
      Matrix mean = Matrix::Zero(w_.past.rows(), w_.future.cols());
      for (const auto& m : members) mean += Checkpoint(m);
      mean /= static_cast<float>(members.size());
      (*results)[method] = Score(mean, t);
    }
    if (!fs::exists(path)) return;
    const double t1 = Now();
    const Matrix pred = Checkpoint(path);
    (*results)[members.empty() ? method : BestMemberMethod(method)] = Score(pred, t1);
  }

  Matrix Checkpoint(const std::string& path) const {
    const CnnCheckpoint ck = LoadCheckpoint(path);
    if (ck.best.alpha != alpha_ || ck.best.beta != beta_) throw std::runtime_error(path + ": alpha/beta differ from run.json");
    if (ck.best.box_inputs() && !w_.has_boxes) {
      throw std::runtime_error(path + ": takes box sizes as inputs (--inputs xywh), but the tracks carry none (w = h = 0)");
    }
    return ck.best.Predict(w_.past, w_.box);
  }

  Evaluated Score(const Matrix& pred, double t_start) const {
    Evaluated e;
    e.pred = pred;
    e.metrics = ComputeMetrics(e.pred, w_.future, block_);
    e.seconds = Now() - t_start;
    return e;
  }

  const std::string dir_;
  const uint32_t alpha_, beta_;
  const EvalWindows& w_;
  const uint32_t block_;
};

// Every method's forecasts and metrics, and what the interval table resamples.
struct Scored {
  std::map<std::string, Evaluated> results;
  std::map<std::string, Matrix> preds;
  Matrix truth;
  std::vector<std::string> cluster;
  Json folds = Json::array();  // a --folds run: each fold's own metrics
  std::vector<std::string> not_scored;  // methods some fold model lacks
};

// The (repeat, fold) model directories of a --folds run.json: repeat 0 for DIR/fold<k>/ (no
// --repeats), r >= 1 for DIR/repeat<r>/fold<k>/.
std::vector<std::pair<size_t, size_t>> FoldModels(const Json& run) {
  std::vector<std::pair<size_t, size_t>> out;
  if (run.contains("repeats") && run.at("repeats").is_array()) {
    for (const auto& r : run.at("repeats")) {
      for (size_t k = 1; k <= r.at("folds").size(); ++k) out.emplace_back(r.at("repeat").get<size_t>(), k);
    }
  } else if (run.contains("folds") && run.at("folds").is_array()) {
    for (size_t k = 1; k <= run.at("folds").size(); ++k) out.emplace_back(0, k);
  }
  return out;
}

// A --folds run: every fold's models forecast every window. A method's error on a window is the
// mean over the K fold models (rows stacked K times, so ComputeMetrics and the cluster bootstrap
// over sequences see each window's K forecasts together): the expected error of a model trained by
// this procedure on (K-1)/K of the training data; "folds" lists each fold's own.
// A --repeats run: the R x K models of every repeat and fold, the same way. A method not in
// every model directory (the paper's row beyond --paper-repeats) is not scored; "not_scored" says so.
Scored ScoreFolds(const std::string& run_dir, const std::vector<std::pair<size_t, size_t>>& repeat_fold, uint32_t alpha,
                  uint32_t beta, const EvalWindows& w, uint32_t block) {
  Scored s;
  std::map<std::string, std::vector<Matrix>> parts;
  std::map<std::string, double> seconds;
  const size_t k_folds = repeat_fold.size();
  for (const auto& [r, k] : repeat_fold) {
    fs::path d(run_dir);
    if (r > 0) d /= "repeat" + std::to_string(r);
    const std::string dir = (d / ("fold" + std::to_string(k))).string();
    if (!fs::is_directory(dir)) {
      throw std::runtime_error(run_dir + ": run.json lists " + std::to_string(k_folds) + " fold models but " + dir +
                               " is missing");
    }
    Json fj = {{"fold", k}, {"methods", Json::object()}};
    if (r > 0) fj["repeat"] = r;
    for (const auto& [name, e] : SavedModels(dir, alpha, beta, w, block).Predict()) {
      parts[name].push_back(e.pred);
      seconds[name] += e.seconds;
      fj["methods"][name] = MethodJson(e);
    }
    s.folds.push_back(fj);
  }
  const Eigen::Index n = w.future.rows();
  s.truth.resize(n * static_cast<Eigen::Index>(k_folds), w.future.cols());
  for (size_t k = 0; k < k_folds; ++k) {
    s.truth.middleRows(static_cast<Eigen::Index>(k) * n, n) = w.future;
    s.cluster.insert(s.cluster.end(), w.cluster.begin(), w.cluster.end());
  }
  for (const auto& [name, ps] : parts) {
    if (ps.size() != k_folds) {  // a method some fold lacks is not scored
      s.not_scored.push_back(name);
      continue;
    }
    Matrix m(s.truth.rows(), s.truth.cols());
    for (size_t k = 0; k < k_folds; ++k) m.middleRows(static_cast<Eigen::Index>(k) * n, n) = ps[k];
    Evaluated e;
    e.pred = m;
    e.metrics = ComputeMetrics(m, s.truth, block);
    e.metrics.windows = static_cast<size_t>(n);
    e.seconds = seconds[name];
    s.preds[name] = std::move(m);
    s.results[name] = std::move(e);
  }
  return s;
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
  const EvalWindows w = LoadWindows(tracks_path, alpha, beta);
  const auto models = FoldModels(run);
  const bool folded = !models.empty();
  Scored scored;
  if (folded) {
    scored = ScoreFolds(run_dir, models, alpha, beta, w, block);
  } else {
    scored.results = SavedModels(run_dir, alpha, beta, w, block).Predict();
    for (const auto& [name, e] : scored.results) scored.preds[name] = e.pred;
    scored.truth = w.future;
    scored.cluster = w.cluster;
  }
  if (scored.results.empty()) throw std::runtime_error(run_dir + ": holds no fitted method");
  std::set<std::string> seqs(w.cluster.begin(), w.cluster.end());
  const Json split = {{"mode", folded ? "eval_folds" : "eval"},
                      {"test_sequences", std::vector<std::string>(seqs.begin(), seqs.end())}};
  const Json counts = {{"tracks", w.counts.tracks}, {"runs", w.counts.runs}, {"windows", w.counts.windows},
                       {"train", 0}, {"val", 0}, {"test", w.windows.size()},
                       {"skipped_failed_tracks", w.counts.skipped_failed_tracks}};
  Json report = ReportHead({{"path", fs::absolute(tracks_path).string()}, {"sha256", w.sha}}, settings.at("seed"),
                           settings, split, counts, alpha, beta, block);
  report["run"] = fs::absolute(run_dir).string();
  for (const auto& [name, e] : scored.results) report["methods"][name] = MethodJson(e);
  FinishReport(&report, scored.results);
  Json table = IntervalTable(scored.preds, scored.truth, scored.cluster, 2000, settings.at("seed").get<uint64_t>());
  if (folded) {
    table["windows"] = w.windows.size();
    table["models_per_window"] = scored.folds.size();
    table["note"] = "each window's error is the mean over the folds' models" +
                    std::string(run.contains("repeats") ? " of every repeat" : "");
    if (!scored.not_scored.empty()) {
      table["not_scored"] = scored.not_scored;
      table["not_scored_why"] = "not in every fold model directory (the paper's row beyond --paper-repeats)";
    }
    report["folds"] = scored.folds;
    SetTableRanking(&table);  // on the windows, not the stacked forecasts
  }
  report["intervals"] = table;
  SetRanking(&report, table);
  formats::EnsureDirectory(out_dir);
  std::vector<std::string> written;
  if (plots) PlotErrorVsHorizon(out_dir, report, &written);
  SaveReport(out_dir, written, &report, out);
  PrintIntervalTable(table, out, folded ? "Evaluation windows (mean over the " + std::to_string(scored.folds.size()) +
                                              " fold models)"
                                        : "Evaluation windows");
  if (!scored.not_scored.empty()) {
    out << "not scored (not in every fold model directory, e.g. the paper's row beyond --paper-repeats):";
    for (const auto& n : scored.not_scored) out << " " << n;
    out << "\n";
  }
  return report;
}

}  // namespace trajcast::train
