// FitAndScore (run_internal.h): every method of the method table fitted on one part's training
// windows and scored on its test windows, with the CNNs' progress bar and one line per CNN.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <ostream>

#include "formats/atomic_file.h"
#include "toolchain/train/methods.h"
#include "toolchain/train/run_internal.h"

namespace trajcast::train::internal {
namespace {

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
    char val[64] = "";
    if (p.last_val_mse >= 0) std::snprintf(val, sizeof val, " val %.1f px^2 %.2f px", p.last_val_mse, p.last_val_ade);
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

Json MatrixToJson(const Matrix& m) {
  return {{"rows", m.rows()}, {"cols", m.cols()}, {"data", std::vector<float>(m.data(), m.data() + m.size())}};
}

Json CheckpointHistorySummary(const Json& header) {
  Json nets = Json::array();
  for (const auto& n : header.at("nets")) {
    nets.push_back({{"first_step", n.at("first_step")}, {"output_steps", n.at("output_steps")},
                    {"best_epoch", n.at("best_epoch")}, {"best_val_mse", n.at("best_val_mse")},
                    {"best_val_ade", n.value("best_val_ade", Json())},
                    {"epochs_run", n.at("history").size()}, {"stopped_early", n.at("stopped")}});
  }
  return nets;
}

class FoldFitter {
 public:
  FoldFitter(const TrainSettings& s, const PartData& d, const std::string& dir, const Json& run_info, std::ostream& out)
      : s_(s), d_(d), dir_(dir), out_(out), block_(s.cnn.report_block), info_(run_info) {
    info_["test_past"] = MatrixToJson(d.test_past);
    if (s.cnn.box_inputs) info_["test_box"] = MatrixToJson(d.test_box);
  }
  FoldOutcome Run();

 private:
  struct Job {  // one CNN method
    std::string name;
    CnnStrategy strategy;
    CnnTrainOptions options;
    const TrainData* data;
  };
  struct Trained {  // one network set
    CnnTrainResult r;
    Json header;
    Matrix pred;
    double eval_seconds = 0;
  };

  void FitBaselines();
  std::vector<Job> Jobs() const;
  // Trains one network set to `path`, stores its test metrics in the checkpoint header.
  Trained TrainOne(const Job& job, const CnnTrainOptions& options, const std::string& path);
  void TrainSingle(const Job& job, const std::string& path);
  // --ensemble N: members with seeds seed, seed+1, ...; the method is their mean forecast, the
  // best-validation member is cnn_<s>.ckpt (what export writes) and its own row.
  void TrainEnsemble(const Job& job, const std::string& path);
  Evaluated Score(Matrix pred, double seconds) const;
  Json TrainingJson(const Trained& t, const TrainData& data) const;
  void ReportLine(const std::string& name, const std::string& label, double seconds, const TrainData& data);

  const TrainSettings& s_;
  const PartData& d_;
  const std::string& dir_;
  std::ostream& out_;
  const uint32_t block_;
  Json info_;  // the run's info and the test inputs, stored in every checkpoint header
  ProgressBar bar_;
  FoldOutcome f_;
};

FoldOutcome FoldFitter::Run() {
  FitBaselines();
  for (const Job& job : Jobs()) {
    const std::string path = (fs::path(dir_) / (job.name + ".ckpt")).string();
    const bool ensemble = s_.ensemble > 1 && job.name == CnnMethod(job.strategy).name;
    if (ensemble) {
      TrainEnsemble(job, path);
    } else {
      TrainSingle(job, path);
    }
  }
  return std::move(f_);
}

void FoldFitter::FitBaselines() {
  f_.baselines.Fit(d_.data.train_past, d_.data.train_future, s_.cnn.relative, d_.data.val_past, d_.data.val_future,
                   d_.train_groups);
  formats::WriteFileAtomically((fs::path(dir_) / "baselines.json").string(), f_.baselines.ToJson().dump());
  for (const auto& name : BaselineNames()) {
    const double tb = Now();
    Evaluated e;
    e.pred = f_.baselines.Predict(name, d_.test_past);
    e.metrics = ComputeMetrics(e.pred, d_.test_future, block_);
    e.seconds = Now() - tb;
    if (f_.baselines.fit_seconds.count(name)) e.seconds += f_.baselines.fit_seconds.at(name);
    f_.results[name] = std::move(e);
  }
}

std::vector<FoldFitter::Job> FoldFitter::Jobs() const {
  std::vector<Job> jobs;
  for (CnnStrategy st : s_.strategies) {  // under --inputs auto the iterative rollout stays on (x, y)
    jobs.push_back({CnnMethod(st).name, st, s_.cnn, &d_.data});
    if (st == CnnStrategy::kIterative) jobs.back().options.box_inputs = false;
  }
  if (s_.paper_row && s_.config != "paper") {
    CnnTrainOptions paper = PaperCnnOptions(s_.cnn);
    paper.epochs = std::min(paper.epochs, s_.paper_epochs);
    jobs.push_back({PaperCnnMethod().name, PaperCnnMethod().strategy, paper, &d_.paper});
  }
  return jobs;
}

FoldFitter::Trained FoldFitter::TrainOne(const Job& job, const CnnTrainOptions& options, const std::string& path) {
  Trained t;
  t.r = TrainCnn(job.strategy, options, *job.data, path, info_, s_.resume,
                 s_.progress ? ProgressFn([this](const ProgressInfo& pi) { bar_(pi); }) : ProgressFn());
  if (s_.progress) bar_.Finish();
  const double te = Now();
  t.pred = t.r.best.Predict(d_.test_past, d_.test_box);
  t.eval_seconds = Now() - te;
  t.header = t.r.header;
  t.header["test_metrics"] = MetricsToJson(ComputeMetrics(t.pred, d_.test_future, block_));
  t.header["train_seconds_total"] = t.r.header.value("train_seconds_total", 0.0) + t.r.seconds;
  UpdateCheckpointHeader(path, t.header);
  return t;
}

void FoldFitter::TrainSingle(const Job& job, const std::string& path) {
  Trained t = TrainOne(job, job.options, path);
  if (job.name == CnnMethod(job.strategy).name) f_.headers[StrategyName(job.strategy)] = t.header;
  f_.training[job.name] = TrainingJson(t, *job.data);
  f_.results[job.name] = Score(std::move(t.pred), t.r.seconds);
  ReportLine(job.name, "", t.r.seconds, *job.data);
}

void FoldFitter::TrainEnsemble(const Job& job, const std::string& path) {
  Matrix sum = Matrix::Zero(d_.test_past.rows(), d_.test_future.cols());
  double seconds = 0, best_val = std::numeric_limits<double>::infinity();
  size_t best = 0;
  std::vector<Trained> members;
  Json member_json = Json::array();
  for (uint32_t m = 0; m < s_.ensemble; ++m) {
    CnnTrainOptions o = job.options;
    o.seed = job.options.seed + m;
    const std::string mpath = (fs::path(dir_) / (job.name + ".member" + std::to_string(m + 1) + ".ckpt")).string();
    Trained t = TrainOne(job, o, mpath);
    const Matrix val_pred = t.r.best.Predict(job.data->val_past, job.data->val_box);
    const Metrics val = ComputeMetrics(val_pred, job.data->val_future, block_);
    sum += t.pred;
    seconds += t.r.seconds;
    const double score = job.options.select == CnnSelect::kAde ? val.ade : val.mse;  // --select
    if (score < best_val) {
      best_val = score;
      best = m;
    }
    member_json.push_back({{"member", m + 1}, {"seed", o.seed}, {"val_mse", val.mse}, {"val_ade", val.ade},
                           {"test_mse", t.header["test_metrics"]["mse"]}, {"test_ade", t.header["test_metrics"]["ade"]},
                           {"seconds", t.r.seconds}});
    members.push_back(std::move(t));
  }
  const std::string best_path = (fs::path(dir_) / (job.name + ".member" + std::to_string(best + 1) + ".ckpt")).string();
  formats::WriteFileAtomically(path, formats::ReadFileBytes(best_path));
  Trained& b = members[best];
  const std::string single_name = BestMemberMethod(job.name);
  f_.training[single_name] = TrainingJson(b, *job.data);
  f_.training[single_name]["member"] = best + 1;
  f_.results[single_name] = Score(b.pred, b.r.seconds);
  f_.headers[StrategyName(job.strategy)] = b.header;
  f_.training[job.name] = {{"ensemble", s_.ensemble}, {"best_member", best + 1}, {"members", member_json},
                           {"seconds_total", seconds}, {"training_windows", job.data->train_past.rows()},
                           {"exported_by_export", single_name}};
  f_.results[job.name] = Score(sum / static_cast<float>(s_.ensemble), seconds);
  ReportLine(job.name, " (mean of " + std::to_string(s_.ensemble) + " seeds)", seconds, *job.data);
  ReportLine(single_name, " (member " + std::to_string(best + 1) + ")", b.r.seconds, *job.data);
}

Evaluated FoldFitter::Score(Matrix pred, double seconds) const {
  Evaluated e;
  e.pred = std::move(pred);
  e.metrics = ComputeMetrics(e.pred, d_.test_future, block_);
  e.seconds = seconds;
  return e;
}

Json FoldFitter::TrainingJson(const Trained& t, const TrainData& data) const {
  return Json{{"seconds_this_invocation", t.r.seconds}, {"seconds_total", t.header["train_seconds_total"]},
              {"resumed", t.r.resumed}, {"epochs_done", t.header.at("epochs_done")},
              {"test_eval_seconds", t.eval_seconds}, {"networks", CheckpointHistorySummary(t.header)},
              {"parameters_per_network", t.r.best.nets.at(0).num_parameters()},
              {"training_windows", data.train_past.rows()}};
}

void FoldFitter::ReportLine(const std::string& name, const std::string& label, double seconds, const TrainData& data) {
  out_ << name << label << ": trained in " << FormatDuration(seconds) << " on " << data.train_past.rows()
       << " windows, test MSE " << std::fixed << std::setprecision(1) << f_.results[name].metrics.mse << " px^2, ADE "
       << std::setprecision(2) << f_.results[name].metrics.ade << " px\n";
  out_.unsetf(std::ios::fixed);
}

}  // namespace

FoldOutcome FitAndScore(const TrainSettings& s, const PartData& d, const std::string& dir, const Json& run_info,
                        std::ostream& out) {
  return FoldFitter(s, d, dir, run_info, out).Run();
}

}  // namespace trajcast::train::internal
