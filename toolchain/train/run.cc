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
#include "host/plot/plot.h"
#include "toolchain/train/baselines.h"
#include "host/sha256.h"
#include "host/version.h"

namespace trajcast::train {
namespace {

using host::Sha256Hex;
using Json = nlohmann::json;
namespace fs = std::filesystem;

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

std::string BlockLabel(uint32_t alpha, uint32_t first, uint32_t last) {
  return "t" + std::to_string(alpha + first) + "-" + std::to_string(alpha + last);
}

std::vector<std::string> BlockLabels(uint32_t alpha, uint32_t horizon, uint32_t block) {
  std::vector<std::string> out;
  for (uint32_t f = 0; f < horizon; f += block) out.push_back(BlockLabel(alpha, f, std::min(horizon, f + block)));
  return out;
}

std::string MethodName(CnnStrategy s) { return std::string("cnn_") + StrategyName(s); }

std::string CheckpointPath(const std::string& dir, CnnStrategy s) {
  return (fs::path(dir) / (MethodName(s) + ".ckpt")).string();
}

Json MatrixToJson(const Matrix& m) {
  return {{"rows", m.rows()}, {"cols", m.cols()}, {"data", std::vector<float>(m.data(), m.data() + m.size())}};
}

// ---------------------------------------------------------------- plots

plot::Series Line(std::string label, std::vector<double> x, std::vector<double> y,
                  plot::Style style = plot::Style::kLine) {
  plot::Series s;
  s.label = std::move(label);
  s.x = std::move(x);
  s.y = std::move(y);
  s.style = style;
  return s;
}

std::vector<double> HistoryField(const Json& history, const char* key) {
  std::vector<double> v;
  for (const auto& h : history) v.push_back(h.at(key).is_null() ? NAN : h.at(key).get<double>());
  return v;
}

std::vector<double> Epochs(const Json& history) { return HistoryField(history, "epoch"); }

void PlotLearning(const std::string& dir, const std::string& strategy, const Json& header,
                  std::vector<std::string>* written) {
  const Json& nets = header.at("nets");
  const std::string units = header.at("normalization").at("relative_to_last").get<bool>()
                                ? "MSE (normalised units)" : "MSE (px^2)";
  if (nets.size() == 1) {
    const Json& h = nets[0].at("history");
    plot::Chart c;
    c.title = "Learning curve: cnn_" + strategy + " (best epoch " + std::to_string(nets[0].at("best_epoch").get<int>()) + ")";
    c.x_label = "epoch";
    c.y_label = units;
    c.log_y = true;
    c.series.push_back(Line("train", Epochs(h), HistoryField(h, "train_loss")));
    c.series.push_back(Line("validation", Epochs(h), HistoryField(h, "val_loss")));
    c.vertical_markers.push_back(nets[0].at("best_epoch").get<double>());
    const std::string path = (fs::path(dir) / ("learning_" + strategy + ".png")).string();
    plot::WriteChartPng(c, path);
    written->push_back(path);
    if (strategy == "joint") {
      // Fig. 4b: the joint model's sub-tasks (horizon blocks) on the validation set.
      plot::Chart b;
      b.title = "Joint CNN: validation MSE per horizon block (Fig. 4b)";
      b.x_label = "epoch";
      b.y_label = "MSE (px^2)";
      b.log_y = true;
      const uint32_t alpha = header.at("alpha");
      const uint32_t horizon = header.at("beta").get<uint32_t>() - alpha;
      const uint32_t block = header.at("settings").at("report_block");
      const auto labels = BlockLabels(alpha, horizon, block);
      for (size_t k = 0; k < labels.size(); ++k) {
        std::vector<double> y;
        for (const auto& e : h) y.push_back(e.at("val_block_mse").at(k).get<double>());
        b.series.push_back(Line(labels[k], Epochs(h), y));
      }
      const std::string p2 = (fs::path(dir) / "fig4b_joint_blocks.png").string();
      plot::WriteChartPng(b, p2);
      written->push_back(p2);
    }
    return;
  }
  // Fig. 5: one panel per independent model.
  std::vector<plot::Chart> panels;
  const uint32_t alpha = header.at("alpha");
  for (const auto& n : nets) {
    const Json& h = n.at("history");
    const uint32_t f = n.at("first_step"), s = n.at("output_steps");
    plot::Chart c;
    c.title = "Independent CNN " + BlockLabel(alpha, f, f + s) + " (best epoch " + std::to_string(n.at("best_epoch").get<int>()) + ")";
    c.x_label = "epoch";
    c.y_label = units;
    c.log_y = true;
    c.series.push_back(Line("train", Epochs(h), HistoryField(h, "train_loss")));
    c.series.push_back(Line("validation", Epochs(h), HistoryField(h, "val_loss")));
    c.vertical_markers.push_back(n.at("best_epoch").get<double>());
    panels.push_back(std::move(c));
  }
  const std::string path = (fs::path(dir) / "fig5_independent.png").string();
  plot::WritePanelsPng(panels, static_cast<int>(std::min<size_t>(3, panels.size())), path);
  written->push_back(path);
}

// Fig. 4a analogue: validation MSE in pixels of every strategy.
void PlotStrategies(const std::string& dir, const std::map<std::string, Json>& headers,
                    std::vector<std::string>* written) {
  plot::Chart c;
  c.title = "Validation MSE per epoch: CNN strategies (Fig. 4a)";
  c.x_label = "epoch";
  c.y_label = "MSE over the horizon (px^2)";
  c.log_y = true;
  for (const auto& [name, h] : headers) {
    const Json& nets = h.at("nets");
    size_t epochs = 0;
    for (const auto& n : nets) epochs = std::max(epochs, n.at("history").size());
    std::vector<double> x, y;
    for (size_t e = 0; e < epochs; ++e) {
      // Independent: the horizon-weighted mean of the blocks; a stopped model keeps its last value.
      double sum = 0, w = 0;
      for (const auto& n : nets) {
        const Json& hist = n.at("history");
        if (hist.empty()) continue;
        const Json& rec = hist.at(std::min(e, hist.size() - 1));
        const double steps = n.at("output_steps").get<double>();
        sum += rec.at("val_mse").is_null() ? NAN : rec.at("val_mse").get<double>() * (nets.size() > 1 ? steps : 1.0);
        w += nets.size() > 1 ? steps : 1.0;
      }
      x.push_back(static_cast<double>(e + 1));
      y.push_back(sum / w);
    }
    c.series.push_back(Line("cnn_" + name, x, y));
  }
  if (c.series.empty()) return;
  const std::string path = (fs::path(dir) / "learning_curves.png").string();
  plot::WriteChartPng(c, path);
  written->push_back(path);
}

void PlotErrorVsHorizon(const std::string& dir, const Json& report, std::vector<std::string>* written) {
  plot::Chart c;
  c.title = "Test RMSE per future step, every method";
  c.x_label = "steps ahead";
  c.y_label = "RMSE (px, per coordinate)";
  c.log_y = true;
  for (const auto& name : MethodOrder()) {
    if (!report.at("methods").contains(name)) continue;
    std::vector<double> x, y;
    const auto& r = report.at("methods").at(name).at("per_step_rmse");
    for (size_t s = 0; s < r.size(); ++s) {
      x.push_back(static_cast<double>(s + 1));
      y.push_back(r[s].get<double>());
    }
    // 10 methods, 8 palette colours: the ones that wrap around are dashed.
    const bool wrapped = c.series.size() >= plot::kPaletteSize;
    c.series.push_back(Line(name, x, y, wrapped ? plot::Style::kDashed : plot::Style::kLinePoints));
  }
  const std::string path = (fs::path(dir) / "error_vs_horizon.png").string();
  plot::WriteChartPng(c, path);
  written->push_back(path);
}

// Fig. 3 analogue: one test window, x and y against time, past / truth / every forecast.
void PlotTrajectory(const std::string& dir, const Window& w, const std::string& title_suffix, uint32_t alpha,
                    const std::map<std::string, Matrix>& forecasts, std::vector<std::string>* written) {
  const uint32_t beta = static_cast<uint32_t>(w.xy.size() / 2);
  std::vector<plot::Chart> panels(2);
  for (int a = 0; a < 2; ++a) {
    plot::Chart& c = panels[static_cast<size_t>(a)];
    c.title = std::string(a == 0 ? "x" : "y") + " of " + title_suffix;
    c.x_label = "frame";
    c.y_label = std::string(a == 0 ? "x" : "y") + " (px)";
    std::vector<double> tp, vp, tf, vf;
    for (uint32_t t = 0; t < beta; ++t) {
      const double frame = static_cast<double>(w.first_frame + t);
      if (t < alpha) {
        tp.push_back(frame);
        vp.push_back(w.xy[2 * t + static_cast<size_t>(a)]);
      }
      if (t + 1 >= alpha) {
        tf.push_back(frame);
        vf.push_back(w.xy[2 * t + static_cast<size_t>(a)]);
      }
    }
    plot::Series past = Line("past (input)", tp, vp, plot::Style::kLinePoints);
    past.color = plot::Color{0, 0, 0};
    plot::Series truth = Line("truth", tf, vf, plot::Style::kLinePoints);
    truth.color = plot::Color{120, 120, 120};
    c.series.push_back(past);
    c.series.push_back(truth);
    size_t colour = 0;
    for (const auto& name : MethodOrder()) {
      auto it = forecasts.find(name);
      if (it == forecasts.end()) continue;
      std::vector<double> x{tp.back()}, y{vp.back()};
      for (Eigen::Index s = 0; s < it->second.cols() / 2; ++s) {
        x.push_back(static_cast<double>(w.first_frame + alpha + s));
        y.push_back(it->second(0, 2 * s + a));
      }
      // Colours wrap after 8 methods; those get points instead of dashes.
      plot::Series f = Line(name, x, y, colour >= plot::kPaletteSize ? plot::Style::kLinePoints : plot::Style::kDashed);
      f.color = plot::PaletteColor(colour++);
      c.series.push_back(f);
    }
    c.vertical_markers.push_back(static_cast<double>(w.first_frame + alpha) - 0.5);
    // Frame the observed and true path: a diverging forecast (constant acceleration often is one)
    // is clipped at the edge instead of flattening every other line.
    double lo = vp.front(), hi = vp.front();
    for (double v : vp) lo = std::min(lo, v), hi = std::max(hi, v);
    for (double v : vf) lo = std::min(lo, v), hi = std::max(hi, v);
    const double pad = 0.75 * std::max(hi - lo, 20.0);
    c.y_min = lo - pad;
    c.y_max = hi + pad;
  }
  const std::string path = (fs::path(dir) / "fig3_trajectory.png").string();
  plot::WritePanelsPng(panels, 2, path, 720, 480);
  written->push_back(path);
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

const std::vector<std::string>& MethodOrder() {
  static const std::vector<std::string> order{"mean", "last_value", "linear_regression", "decision_tree",
                                              "constant_velocity", "constant_acceleration", "kalman",
                                              "cnn_joint", "cnn_independent", "cnn_iterative"};
  return order;
}

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

Json MetricsToJson(const Metrics& m) {
  return {{"mse", m.mse}, {"ade", m.ade}, {"fde", m.fde}, {"per_step_rmse", m.per_step_rmse},
          {"block_mse", m.block_mse}, {"median_displacement", m.median_displacement},
          {"p90_displacement", m.p90_displacement}, {"windows", m.windows}};
}

void ValidateSettings(const TrainSettings& s) {
  if (s.tracks.empty()) throw std::runtime_error("--tracks is required");
  if (s.out.empty()) throw std::runtime_error("--out is required");
  if (!fs::exists(s.tracks)) throw std::runtime_error("--tracks " + s.tracks + ": no such file");
  if (s.alpha == 0) throw std::runtime_error("--alpha must be at least 1");
  if (s.alpha >= s.beta) {
    throw std::runtime_error("--alpha (" + std::to_string(s.alpha) + ") must be less than --beta (" +
                             std::to_string(s.beta) + ")");
  }
  if (s.alpha < 3) throw std::runtime_error("--alpha must be at least 3 (constant acceleration and Kalman need 3 steps)");
  if (s.stride == 0) throw std::runtime_error("--stride must be at least 1");
  if (s.strategies.empty()) throw std::runtime_error("--strategy: nothing to train");
  if (!(s.split.test_fraction > 0 && s.split.test_fraction < 1)) throw std::runtime_error("--test-fraction must be in (0, 1)");
  if (!(s.split.val_fraction > 0 && s.split.val_fraction < 1)) throw std::runtime_error("--val-fraction must be in (0, 1)");
  if (s.cnn.epochs == 0) throw std::runtime_error("--epochs must be at least 1");
  if (s.cnn.batch == 0) throw std::runtime_error("--batch must be at least 1");
  if (!(s.cnn.lr > 0) || !std::isfinite(s.cnn.lr)) throw std::runtime_error("--lr must be positive");
  if (s.cnn.patience == 0) throw std::runtime_error("--patience must be at least 1");
  const uint32_t horizon = s.beta - s.alpha;
  if (s.cnn.blocks == 0 || s.cnn.blocks > horizon) {
    throw std::runtime_error("--blocks must be in [1, beta - alpha = " + std::to_string(horizon) + "]");
  }
  if (s.cnn.cnn.kernel == 0) throw std::runtime_error("--kernel must be at least 1");
  if (s.cnn.cnn.filters.empty()) throw std::runtime_error("--filters must list at least one layer");
  for (uint32_t f : s.cnn.cnn.filters) {
    if (f == 0) throw std::runtime_error("--filters: a layer with 0 filters");
  }
  for (uint32_t d : s.cnn.cnn.dense) {
    if (d == 0) throw std::runtime_error("--dense: a layer with 0 units");
  }
  if (s.resume && s.overwrite) throw std::runtime_error("--resume and --overwrite exclude each other");
}

Json SettingsToJson(const TrainSettings& s) {
  Json strategies = Json::array();
  for (auto st : s.strategies) strategies.push_back(StrategyName(st));
  return {{"config", s.config},
          {"alpha", s.alpha},
          {"beta", s.beta},
          {"stride", s.stride},
          {"split", s.split.mode == SplitMode::kSequence ? "sequence" : "random"},
          {"test_fraction", s.split.test_fraction},
          {"val_fraction", s.split.val_fraction},
          {"seed", s.split.seed},
          {"normalize", s.cnn.relative ? "relative" : "none"},
          {"strategies", strategies},
          {"epochs", s.cnn.epochs},
          {"batch", s.cnn.batch},
          {"lr", s.cnn.lr},
          {"patience", s.cnn.patience},
          {"blocks", s.cnn.blocks},
          {"report_block", s.cnn.report_block},
          {"kernel", s.cnn.cnn.kernel},
          {"filters", s.cnn.cnn.filters},
          {"dense", s.cnn.cnn.dense},
          {"activation", formats::ActivationName(s.cnn.cnn.activation)},
          {"iterative_offsets", s.cnn.iterative_offsets},
          {"threads", s.cnn.threads}};
}

namespace {

// What must not change for --resume: everything but epochs, patience, threads, plots.
Json Fingerprint(const Json& settings, const std::string& sha) {
  Json f = settings;
  f.erase("epochs");
  f.erase("patience");
  f.erase("threads");
  f.erase("strategies");
  f["tracks_sha256"] = sha;
  return f;
}

struct Evaluated {
  Matrix pred;
  Metrics metrics;
  double seconds = 0;
};

Json MethodJson(const Evaluated& e) {
  Json j = MetricsToJson(e.metrics);
  j["seconds"] = e.seconds;
  return j;
}

void FinishReport(Json* report, const std::map<std::string, Evaluated>& results) {
  std::string best;
  double best_mse = INFINITY;
  for (const auto& [name, e] : results) {
    if (e.metrics.mse < best_mse) {
      best_mse = e.metrics.mse;
      best = name;
    }
  }
  (*report)["best_method"] = best;
  if (report->at("methods").contains("cnn_independent")) {
    double sum = 0;
    for (const auto& b : report->at("methods").at("cnn_independent").at("block_mse")) sum += b.get<double>();
    (*report)["methods"]["cnn_independent"]["block_mse_sum"] = sum;
  }
}

}  // namespace

Json RunTrain(const TrainSettings& s, std::ostream& out) {
  ValidateSettings(s);
  const double t0 = Now();
  const std::string text = ReadText(s.tracks);
  const std::string sha = Sha256Hex(text);
  const formats::TracksFile tracks = formats::ParseTracksCsv(text, s.tracks);
  WindowCounts counts;
  const std::vector<Window> windows = CutWindows(tracks, s.alpha, s.beta, s.stride, &counts);
  if (windows.empty()) {
    throw std::runtime_error(s.tracks + ": no run of " + std::to_string(s.beta) + " consecutive frames (--beta)");
  }
  const Split split = SplitWindows(windows, s.split);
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
  Json window_ids = Json::array();
  std::vector<std::string> part_of(windows.size(), "train");
  for (size_t i : split.val) part_of[i] = "val";
  for (size_t i : split.test) part_of[i] = "test";
  for (size_t i = 0; i < windows.size(); ++i) {
    window_ids.push_back({windows[i].sequence, windows[i].track_id, windows[i].first_frame, part_of[i]});
  }
  Json split_json = {{"mode", settings.at("split")},
                     {"test_fraction", s.split.test_fraction},
                     {"val_fraction", s.split.val_fraction},
                     {"train_sequences", split.train_sequences},
                     {"val_sequences", split.val_sequences},
                     {"test_sequences", split.test_sequences}};
  Json counts_json = {{"tracks", counts.tracks}, {"runs", counts.runs}, {"windows", counts.windows},
                      {"train", split.train.size()}, {"val", split.val.size()}, {"test", split.test.size()},
                      {"skipped_failed_tracks", counts.skipped_failed_tracks}};
  Json run = {{"format", "trajcast-run"}, {"version", 1}, {"tool_version", kToolVersion},
              {"created_utc", UtcNow()}, {"tracks", {{"path", fs::absolute(s.tracks).string()}, {"sha256", sha}}},
              {"settings", settings}, {"fingerprint", fingerprint}, {"split", split_json},
              {"counts", counts_json}, {"windows", {{"columns", {"sequence", "track_id", "first_frame", "part"}},
                                                   {"rows", window_ids}}}};
  formats::WriteFileAtomically(run_path, run.dump(1));

  out << "windows: " << windows.size() << " from " << counts.runs << " runs of " << counts.tracks
      << " tracks; train " << split.train.size() << ", val " << split.val.size() << ", test "
      << split.test.size() << " (split " << settings.at("split").get<std::string>() << ", seed " << s.split.seed
      << ")\n";
  const uint32_t horizon = s.beta - s.alpha;
  TrainData data;
  data.train_past = Steps(windows, split.train, 0, s.alpha);
  data.train_future = Steps(windows, split.train, s.alpha, horizon);
  data.val_past = Steps(windows, split.val, 0, s.alpha);
  data.val_future = Steps(windows, split.val, s.alpha, horizon);
  const Matrix test_past = Steps(windows, split.test, 0, s.alpha);
  const Matrix test_future = Steps(windows, split.test, s.alpha, horizon);
  const uint32_t block = s.cnn.report_block;

  // Baselines, fitted on the training windows (none has a hyperparameter to select on validation).
  std::map<std::string, Evaluated> results;
  std::map<std::string, Matrix> sample_forecasts;
  uint64_t sample_state = s.split.seed ^ 0x5A5A5A5Aull;  // the Fig. 3 window
  const size_t sample = static_cast<size_t>(SplitMix64(&sample_state) % split.test.size());
  Baselines baselines;
  baselines.Fit(data.train_past, data.train_future, s.cnn.relative);
  formats::WriteFileAtomically((fs::path(s.out) / "baselines.json").string(), baselines.ToJson().dump());
  for (const auto& name : Baselines::Names()) {
    const double tb = Now();
    Evaluated e;
    e.pred = baselines.Predict(name, test_past);
    e.metrics = ComputeMetrics(e.pred, test_future, block);
    e.seconds = Now() - tb;
    if (name == "linear_regression") e.seconds += baselines.fit_seconds_linear;
    if (name == "decision_tree") e.seconds += baselines.fit_seconds_tree;
    if (name == "kalman") e.seconds += baselines.fit_seconds_kalman;
    sample_forecasts[name] = e.pred.row(static_cast<Eigen::Index>(sample));
    results[name] = std::move(e);
  }

  // CNNs.
  Json run_info = {{"settings", settings}, {"fingerprint", fingerprint}, {"tracks_sha256", sha},
                   {"tool_version", kToolVersion}, {"test_past", MatrixToJson(test_past)}};
  std::map<std::string, Json> headers, training;
  ProgressBar bar;
  for (CnnStrategy st : s.strategies) {
    const std::string name = MethodName(st);
    const std::string path = CheckpointPath(s.out, st);
    CnnTrainResult r = TrainCnn(st, s.cnn, data, path, run_info, s.resume,
                                s.progress ? ProgressFn([&bar](const ProgressInfo& p) { bar(p); }) : ProgressFn());
    if (s.progress) bar.Finish();
    Evaluated e;
    const double te = Now();
    e.pred = r.best.Predict(test_past);
    e.metrics = ComputeMetrics(e.pred, test_future, block);
    e.seconds = r.seconds;
    const double eval_seconds = Now() - te;
    // Store the test metrics in the checkpoint (the exporter copies them into the provenance).
    Json header = r.header;
    header["test_metrics"] = MetricsToJson(e.metrics);
    header["train_seconds_total"] = r.header.value("train_seconds_total", 0.0) + r.seconds;
    UpdateCheckpointHeader(path, header);
    headers[StrategyName(st)] = header;
    training[name] = {{"seconds_this_invocation", r.seconds}, {"seconds_total", header["train_seconds_total"]},
                      {"resumed", r.resumed}, {"epochs_done", header.at("epochs_done")},
                      {"test_eval_seconds", eval_seconds}, {"networks", CheckpointHistorySummary(header)},
                      {"parameters_per_network", r.best.nets.at(0).num_parameters()}};
    sample_forecasts[name] = e.pred.row(static_cast<Eigen::Index>(sample));
    results[name] = std::move(e);
    out << name << ": trained in " << FormatDuration(r.seconds) << ", test MSE "
        << std::fixed << std::setprecision(1) << results[name].metrics.mse << " px^2\n";
    out.unsetf(std::ios::fixed);
  }

  Json report = {{"format", "trajcast-report"}, {"version", 1}, {"tool_version", kToolVersion},
                 {"created_utc", UtcNow()}, {"tracks", run.at("tracks")}, {"seed", s.split.seed},
                 {"settings", settings}, {"split", split_json}, {"counts", counts_json},
                 {"horizon_block", block}, {"blocks", BlockLabels(s.alpha, horizon, block)},
                 {"alpha", s.alpha}, {"beta", s.beta}};
  report["methods"] = Json::object();
  for (const auto& [name, e] : results) {
    report["methods"][name] = MethodJson(e);
    if (training.count(name)) report["methods"][name]["training"] = training[name];
  }
  report["methods"]["decision_tree"]["leaves"] = baselines.tree.leaves();
  report["methods"]["decision_tree"]["depth"] = baselines.tree.depth();
  report["methods"]["kalman"]["q"] = baselines.kalman.q;
  report["methods"]["kalman"]["r"] = baselines.kalman.r;
  FinishReport(&report, results);
  report["wall_seconds"] = Now() - t0;

  std::vector<std::string> written;
  if (s.plots) {
    for (const auto& [st, h] : headers) PlotLearning(s.out, st, h, &written);
    PlotStrategies(s.out, headers, &written);
    PlotErrorVsHorizon(s.out, report, &written);
    const Window& w = windows[split.test[sample]];
    PlotTrajectory(s.out, w, "sequence " + w.sequence + " track " + std::to_string(w.track_id) + " (test)", s.alpha,
                   sample_forecasts, &written);
  }
  report["plots"] = Json::array();
  for (const auto& p : written) report["plots"].push_back(fs::path(p).filename().string());
  formats::WriteFileAtomically((fs::path(s.out) / "report.json").string(), report.dump(1));
  PrintTables(report, out);
  return report;
}

Json RunEval(const std::string& tracks_path, const std::string& run_dir, const std::string& out_dir,
             std::ostream& out, bool plots) {
  const std::string run_path = (fs::path(run_dir) / "run.json").string();
  if (!fs::exists(run_path)) throw std::runtime_error(run_dir + ": not a training run (no run.json)");
  const Json run = ReadJson(run_path);
  const Json& settings = run.at("settings");
  const uint32_t alpha = settings.at("alpha"), beta = settings.at("beta"), stride = settings.at("stride");
  const uint32_t block = settings.at("report_block");
  const std::string text = ReadText(tracks_path);
  const formats::TracksFile tracks = formats::ParseTracksCsv(text, tracks_path);
  WindowCounts counts;
  const std::vector<Window> windows = CutWindows(tracks, alpha, beta, stride, &counts);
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
  for (CnnStrategy st : {CnnStrategy::kJoint, CnnStrategy::kIndependent, CnnStrategy::kIterative}) {
    const std::string path = CheckpointPath(run_dir, st);
    if (!fs::exists(path)) continue;
    const CnnCheckpoint ck = LoadCheckpoint(path);
    if (ck.best.alpha != alpha || ck.best.beta != beta) throw std::runtime_error(path + ": alpha/beta differ from run.json");
    const double t = Now();
    Evaluated e;
    e.pred = ck.best.Predict(past);
    e.metrics = ComputeMetrics(e.pred, future, block);
    e.seconds = Now() - t;
    results[MethodName(st)] = std::move(e);
  }
  if (results.empty()) throw std::runtime_error(run_dir + ": holds no fitted method");
  std::set<std::string> seqs;
  for (const auto& w : windows) seqs.insert(w.sequence);
  Json report = {{"format", "trajcast-report"}, {"version", 1}, {"tool_version", kToolVersion},
                 {"created_utc", UtcNow()},
                 {"tracks", {{"path", fs::absolute(tracks_path).string()}, {"sha256", Sha256Hex(text)}}},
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
  formats::EnsureDirectory(out_dir);
  std::vector<std::string> written;
  if (plots) PlotErrorVsHorizon(out_dir, report, &written);
  report["plots"] = Json::array();
  for (const auto& p : written) report["plots"].push_back(fs::path(p).filename().string());
  formats::WriteFileAtomically((fs::path(out_dir) / "report.json").string(), report.dump(1));
  PrintTables(report, out);
  return report;
}

void PrintTables(const Json& report, std::ostream& out) {
  const Json& methods = report.at("methods");
  const auto labels = report.at("blocks").get<std::vector<std::string>>();
  char buf[256];
  out << "\nTable 1: test MSE (px^2) per horizon block (the paper printed the independent CNN's row)\n";
  std::snprintf(buf, sizeof buf, "%-24s", "method");
  out << buf;
  for (const auto& l : labels) {
    std::snprintf(buf, sizeof buf, "%12s", l.c_str());
    out << buf;
  }
  out << "\n";
  std::vector<std::string> t1{"cnn_independent"};
  for (const auto& n : MethodOrder()) {
    if (n != "cnn_independent") t1.push_back(n);
  }
  for (const auto& name : t1) {
    if (!methods.contains(name)) continue;
    std::snprintf(buf, sizeof buf, "%-24s", name.c_str());
    out << buf;
    for (const auto& v : methods.at(name).at("block_mse")) {
      std::snprintf(buf, sizeof buf, "%12.1f", v.get<double>());
      out << buf;
    }
    out << "\n";
  }
  out << "\nTable 2: test MSE (px^2, mean over x, y and all " << methods.begin()->at("per_step_rmse").size()
      << " future steps) on " << report.at("counts").at("test") << " windows; ADE/FDE/median/p90 in px\n";
  std::snprintf(buf, sizeof buf, "%-40s %12s %9s %9s %9s %9s\n", "method", "MSE", "ADE", "FDE", "median", "p90");
  out << buf;
  // The paper's rows first, in its order, then ours.
  const std::vector<std::pair<std::string, std::string>> rows{
      {"decision_tree", "Decision tree"},       {"last_value", "Last value"},
      {"linear_regression", "Linear regression"}, {"mean", "Mean"},
      {"cnn_independent", "Independent CNN (mean of blocks)"}, {"cnn_joint", "Joint CNN"},
      {"constant_velocity", "+ Constant velocity"}, {"constant_acceleration", "+ Constant acceleration"},
      {"kalman", "+ Kalman filter (CV)"},         {"cnn_iterative", "+ Iterative CNN"}};
  for (const auto& [key, label] : rows) {
    if (!methods.contains(key)) continue;
    const Json& m = methods.at(key);
    std::snprintf(buf, sizeof buf, "%-40s %12.1f %9.2f %9.2f %9.2f %9.2f\n", label.c_str(), m.at("mse").get<double>(),
                  m.at("ade").get<double>(), m.at("fde").get<double>(), m.at("median_displacement").get<double>(),
                  m.at("p90_displacement").get<double>());
    out << buf;
    if (key == "cnn_independent" && m.contains("block_mse_sum")) {
      std::snprintf(buf, sizeof buf, "%-40s %12.1f\n", "  (sum of its blocks, as the paper printed)",
                    m.at("block_mse_sum").get<double>());
      out << buf;
    }
  }
  out << "best by MSE: " << report.value("best_method", std::string("?")) << "\n";
}

}  // namespace trajcast::train
