// RunTrain (run.h): one split's run directory, report.json and plots; the protocol and the
// pieces every run shares (run_internal.h).
#include "toolchain/train/run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "formats/atomic_file.h"
#include "formats/tracks_csv.h"
#include "toolchain/train/baselines.h"
#include "toolchain/train/methods.h"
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

}  // namespace internal

namespace {

using namespace internal;  // NOLINT: the run's shared pieces (run_internal.h)
namespace fs = std::filesystem;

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
  for (size_t i : d.train_idx) d.train_groups.push_back(tw[i].sequence);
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

Json ReportHead(const Json& tracks, const Json& seed, const Json& settings, const Json& split, const Json& counts,
                uint32_t alpha, uint32_t beta, uint32_t block) {
  return {{"format", "trajcast-report"}, {"version", 1}, {"tool_version", kToolVersion},
          {"created_utc", UtcNow()}, {"tracks", tracks}, {"seed", seed},
          {"settings", settings}, {"split", split}, {"counts", counts},
          {"horizon_block", block}, {"blocks", BlockLabels(alpha, beta - alpha, block)},
          {"alpha", alpha}, {"beta", beta}, {"methods", Json::object()}};
}

void SaveReport(const std::string& dir, const std::vector<std::string>& written, Json* report, std::ostream& out) {
  (*report)["plots"] = Json::array();
  for (const auto& path : written) (*report)["plots"].push_back(fs::path(path).filename().string());
  formats::WriteFileAtomically((fs::path(dir) / "report.json").string(), report->dump(1));
  PrintTables(*report, out);
}

}  // namespace internal

namespace {

// The run directory: refuse to mix runs.
void PrepareRunDirectory(const TrainSettings& s, const std::string& run_path, const Json& fingerprint) {
  formats::EnsureDirectory(s.out);
  formats::RemoveStaleTemporaries(s.out);  // what a killed earlier run left half-written
  if (!fs::exists(run_path)) return;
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

// run.json's "windows" rows: every window of each part.
Json WindowIds(const TrainSettings& s, const Protocol& p, const PartData& d) {
  const std::vector<Window>& tw = s.split.mode == SplitMode::kRandom ? p.test_windows : p.train_windows;
  Json window_ids = Json::array();
  for (size_t i : d.train_idx) window_ids.push_back({tw[i].sequence, tw[i].track_id, tw[i].first_frame, "train"});
  for (size_t i : d.val_idx) window_ids.push_back({tw[i].sequence, tw[i].track_id, tw[i].first_frame, "val"});
  for (size_t i : d.test_idx) {
    const Window& w = p.test_windows[i];
    window_ids.push_back({w.sequence, w.track_id, w.first_frame, "test"});
  }
  return window_ids;
}

Json SplitJson(const TrainSettings& s, const Split& split, const Json& settings) {
  return {{"mode", settings.at("split")},
          {"test_fraction", s.split.test_fraction},
          {"val_fraction", s.split.val_fraction},
          {"val_motion_ratio", std::isfinite(split.val_motion_ratio) ? Json(split.val_motion_ratio) : Json()},
          {"test_stride", s.beta},
          {"train_stride", s.stride},
          {"train_sequences", split.train_sequences},
          {"val_sequences", split.val_sequences},
          {"test_sequences", split.test_sequences}};
}

Json CountsJson(const WindowCounts& counts, const PartData& d) {
  return {{"tracks", counts.tracks}, {"runs", counts.runs}, {"windows", counts.windows},
          {"train", d.train_idx.size()}, {"val", d.val_idx.size()}, {"test", d.test_idx.size()},
          {"skipped_failed_tracks", counts.skipped_failed_tracks}};
}

// Every method's metrics, the CNNs' training summaries and what the fitted baselines show.
Json MethodsJson(const FoldOutcome& f) {
  Json methods = Json::object();
  for (const auto& [name, e] : f.results) {
    methods[name] = MethodJson(e);
    if (f.training.count(name)) methods[name]["training"] = f.training.at(name);
  }
  for (const Method& m : Methods()) {
    if (m.kind != MethodKind::kBaseline || m.baseline->fitted == nullptr) continue;
    methods[m.name].update(m.baseline->fitted(f.baselines));
  }
  return methods;
}

// The learning curves, error against horizon and Fig. 3 (test window `w`) of a run.
std::vector<std::string> PlotRun(const TrainSettings& s, const FoldOutcome& f, const Json& report, const Window& w,
                                 size_t sample) {
  std::vector<std::string> written;
  std::map<std::string, Matrix> sample_forecasts;
  for (const auto& [name, e] : f.results) sample_forecasts[name] = e.pred.row(static_cast<Eigen::Index>(sample));
  for (const auto& [st, h] : f.headers) PlotLearning(s.out, st, h, &written);
  PlotStrategies(s.out, f.headers, &written);
  PlotErrorVsHorizon(s.out, report, &written);
  PlotTrajectory(s.out, w, "sequence " + w.sequence + " track " + std::to_string(w.track_id) + " (test)", s.alpha,
                 sample_forecasts, &written);
  return written;
}

}  // namespace

Json RunTrain(const TrainSettings& s_flags, std::ostream& out) {
  if (s_flags.folds >= 2) return RunCrossVal(s_flags, out);
  ValidateSettings(s_flags);
  const double t0 = Now();
  const Protocol p = CutProtocol(s_flags);
  const TrainSettings s = ResolveInputs(s_flags, p.test_windows, out);
  SplitOptions so = s.split;
  so.alpha = s.alpha;
  const Split split = SplitWindows(p.test_windows, so);
  const Json settings = SettingsToJson(s);
  const Json fingerprint = Fingerprint(settings, p.sha);
  const std::string run_path = (fs::path(s.out) / "run.json").string();
  PrepareRunDirectory(s, run_path, fingerprint);
  const PartData d = MakePartData(s, p, split);
  const Json split_json = SplitJson(s, split, settings), counts_json = CountsJson(p.counts, d);
  const Json tracks = {{"path", fs::absolute(s.tracks).string()}, {"sha256", p.sha}};
  const Json run = {{"format", "trajcast-run"}, {"version", 1}, {"tool_version", kToolVersion},
                    {"created_utc", UtcNow()}, {"tracks", tracks}, {"settings", settings},
                    {"fingerprint", fingerprint}, {"split", split_json}, {"counts", counts_json},
                    {"windows", {{"columns", {"sequence", "track_id", "first_frame", "part"}}, {"rows", WindowIds(s, p, d)}}}};
  formats::WriteFileAtomically(run_path, run.dump(1));

  const WindowCounts& counts = p.counts;
  out << "windows: " << counts.windows << " at stride " << s.beta << " from " << counts.runs << " runs of "
      << counts.tracks << " tracks; train " << d.train_idx.size() << " and val " << d.val_idx.size()
      << " at stride " << s.stride << ", test " << d.test_idx.size() << " at stride " << s.beta << " (split "
      << settings.at("split").get<std::string>() << ", seed " << s.split.seed << ")\n";
  uint64_t sample_state = s.split.seed ^ 0x5A5A5A5Aull;  // the Fig. 3 window
  const size_t sample = static_cast<size_t>(SplitMix64(&sample_state) % split.test.size());

  const Json run_info = {{"settings", settings}, {"fingerprint", fingerprint}, {"tracks_sha256", p.sha},
                         {"tool_version", kToolVersion}};
  const FoldOutcome f = FitAndScore(s, d, s.out, run_info, out);
  Json report = ReportHead(tracks, s.split.seed, settings, split_json, counts_json, s.alpha, s.beta, s.cnn.report_block);
  report["methods"] = MethodsJson(f);
  FinishReport(&report, f.results);
  std::map<std::string, Matrix> preds;
  for (const auto& [name, e] : f.results) preds[name] = e.pred;
  std::vector<std::string> cluster;
  for (size_t i : d.test_idx) cluster.push_back(p.test_windows[i].sequence);
  const Json table = IntervalTable(preds, d.test_future, cluster, s.bootstrap, s.split.seed);
  report["intervals"] = table;
  SetRanking(&report, table);
  report["wall_seconds"] = Now() - t0;
  std::vector<std::string> written;
  if (s.plots) written = PlotRun(s, f, report, p.test_windows[split.test[sample]], sample);
  SaveReport(s.out, written, &report, out);
  PrintIntervalTable(table, out, "Test windows");
  return report;
}

}  // namespace trajcast::train
