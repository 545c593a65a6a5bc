#include "firmware_sim/cli.h"

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>

#include "formats/kitti_labels.h"
#include "firmware_sim/report.h"
#include "formats/atomic_file.h"
#include "formats/model_file.h"
#include "formats/tracks_csv.h"

#include "host/plot/plot.h"

namespace trajcast::firmware_sim {

namespace {
// CLI11's PositiveNumber and NonNegativeNumber state their range as "0.000000 to 1.797...e308"
// written out in full (300 digits); these say it in words.
CLI::Validator Positive() {
  return CLI::Validator(
      [](std::string& s) {
        double v = 0;
        if (!CLI::detail::lexical_cast(s, v)) return "'" + s + "' is not a number";
        if (!(v > 0) || !std::isfinite(v)) return "must be a positive number, got " + s;
        return std::string();
      },
      "POSITIVE", "positive");
}
CLI::Validator NonNegative() {
  return CLI::Validator(
      [](std::string& s) {
        double v = 0;
        if (!CLI::detail::lexical_cast(s, v)) return "'" + s + "' is not a number";
        if (!(v >= 0) || !std::isfinite(v)) return "must be zero or a positive number, got " + s;
        return std::string();
      },
      "NONNEGATIVE", "non-negative");
}
}  // namespace

void AddSimulateOptions(CLI::App& app, CommandLine& cl) {
  app.add_option("--model", cl.model, "model file (.tcm) exported by `trajcast export`")->required();
  CLI::Option_group* input = app.add_option_group("input", "the tracks to replay (exactly one)");
  input->add_option("--tracks", cl.tracks, "tracks CSV (sequence,track_id,frame,cx,cy,w,h,...)");
  input->add_option("--kitti", cl.kitti, "KITTI tracking label file or label_02 directory (Car/Van/Truck)");
  input->require_option(1);
  app.add_option("--report", cl.report, "report.json to write (atomically)")->required();
  app.add_option("--fps", cl.sim.fps, "frame rate of the tracks; --realtime paces at it; default deadline 1e6/fps")
      ->check(Positive())
      ->capture_default_str();
  app.add_option("--deadline-us", cl.sim.deadline_us, "per-frame compute budget in microseconds (default: 1e6/fps)")
      ->check(Positive());
  app.add_option("--max-vehicles", cl.sim.max_vehicles, "runtime capacity (vehicles tracked at once)")
      ->check(CLI::Range(1u, 4096u))
      ->capture_default_str();
  app.add_option("--every", cl.sim.every, "forecast every ready vehicle every K frames")
      ->check(CLI::Range(1u, 1u << 20))
      ->capture_default_str();
  app.add_flag("--realtime", cl.sim.realtime, "pace frames to the wall clock at --fps");
  app.add_option("--arena-bytes", cl.sim.arena_bytes, "arena size (default: exactly what the model needs)")
      ->check(CLI::Range(uint64_t{1}, uint64_t{1} << 40));
  app.add_option("--evict-after", cl.sim.evict_after,
                 "remove a vehicle after N frames without an accepted observation (0: never)")
      ->capture_default_str();
  app.add_flag("!--no-degraded-mode", cl.sim.degraded_mode,
               "always run the network, even when the frame's budget is spent");
  app.add_option("--forecast", cl.sim.batch,
                 "batch: one ForecastSelected per frame for the ready vehicles seen in it (weights read once per "
                 "group of the model's batch capacity); single: one Forecast per vehicle (default: batch)")
      ->transform(CLI::CheckedTransformer(std::map<std::string, bool>{{"batch", true}, {"single", false}}));
  app.add_option("--warmup", cl.sim.warmup_forecasts, "timed warm-up forecasts (degraded-mode cost estimate)")
      ->check(CLI::Range(1u, 10000u))
      ->capture_default_str();
  app.add_option("--histogram-png", cl.histogram_png, "also draw the per-frame latency histogram as a PNG");
  app.add_option("--histogram-bins", cl.sim.histogram_bins, "latency histogram bins")
      ->check(CLI::Range(1u, 10000u))
      ->capture_default_str();
  app.add_flag("--quiet", cl.quiet, "no summary on stdout");
  // Fault injection.
  app.add_option("--seed", cl.faults.seed, "fault-injection seed")->capture_default_str();
  app.add_option("--drop", cl.faults.drop, "P: an observation never arrives")->check(CLI::Range(0.0, 1.0));
  app.add_option("--nan", cl.faults.nan, "P: an observation arrives with x = NaN")->check(CLI::Range(0.0, 1.0));
  app.add_option("--duplicate", cl.faults.duplicate, "P: an observation arrives twice")->check(CLI::Range(0.0, 1.0));
  app.add_option("--shuffle", cl.faults.shuffle, "P: an observation arrives one frame late")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--id-switch", cl.faults.id_switch, "P: the rest of the track arrives under a new id")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--burst", cl.faults.burst, "N extra vehicles appearing at once")->check(CLI::Range(0u, 1u << 20));
  app.add_option("--burst-frame", cl.faults.burst_frame, "replay frame of the burst (default: the middle)")
      ->check(NonNegative());
  app.add_option("--burst-length", cl.faults.burst_length, "frames each burst vehicle lives")
      ->check(CLI::Range(1u, 1u << 20))
      ->capture_default_str();
}

void RunSimulate(const CommandLine& cl) {
  const std::vector<uint8_t> model = formats::ReadFileBytes(cl.model);
  const bool kitti = !cl.kitti.empty();
  const std::string tracks_path = kitti ? cl.kitti : cl.tracks;
  const formats::TracksFile tracks = kitti ? formats::ReadKittiLabels(cl.kitti) : formats::ReadTracksCsv(cl.tracks);
  Feed feed;
  try {
    feed = BuildFeed(tracks, cl.faults);
  } catch (const std::exception& e) {
    throw std::runtime_error(tracks_path + ": " + e.what());
  }

  SimResult result;
  try {
    result = Simulate(model.data(), model.size(), feed, cl.sim);
  } catch (const RuntimeError& e) {
    throw std::runtime_error(cl.model + ": " + e.what());
  }

  ReportInputs inputs;
  inputs.model_path = cl.model;
  inputs.tracks_path = tracks_path;
  inputs.tracks_format = kitti ? "kitti" : "tracks_csv";
  inputs.faults = cl.faults;
  const formats::ProvenanceSpec provenance = formats::ReadProvenance(model.data(), model.size());
  inputs.model_method = provenance.method;
  inputs.model_tool_version = provenance.tool_version;
  inputs.model_created_utc = provenance.created_utc;
  const nlohmann::ordered_json report = ReportJson(result, feed, inputs);

  if (!cl.histogram_png.empty()) {
    plot::Histogram h;
    h.title = "per-frame compute time, " + std::to_string(result.frames) + " frames (dashed: median, p99, deadline)";
    h.x_label = "microseconds";
    h.y_label = "frames";
    h.bin_edges = result.histogram.edges_us;
    h.counts.assign(result.histogram.counts.begin(), result.histogram.counts.end());
    h.log_y = true;
    h.vertical_markers = {result.latency.median, result.latency.p99};
    if (result.deadline_us <= result.histogram.edges_us.back()) h.vertical_markers.push_back(result.deadline_us);
    plot::WriteHistogramPng(h, cl.histogram_png);
  }
  formats::WriteFileAtomically(cl.report, report.dump(2) + "\n");

  if (!cl.quiet) {
    std::printf(
        "firmware_sim: %u frames, %llu forecasts (%llu degraded, %s mode), frame latency median %.1f us, p99 %.1f us, "
        "max %.1f us, per forecast median %.2f us, %llu deadline misses (deadline %.0f us per frame), heap "
        "allocations after init %llu, ADE %.2f px, FDE %.2f px -> %s\n",
        result.frames, static_cast<unsigned long long>(result.forecasts),
        static_cast<unsigned long long>(result.degraded_forecasts), result.batch ? "batch" : "single",
        result.latency.median, result.latency.p99, result.latency.max, result.forecast_latency.median,
        static_cast<unsigned long long>(result.deadline_misses), result.deadline_us,
        static_cast<unsigned long long>(result.heap_allocations_after_init), result.all.ade, result.all.fde,
        cl.report.c_str());
  }
  if (!result.allocation_counter_verified) {
    std::fprintf(stderr, "firmware_sim: warning: the allocation counter's positive control failed (%s); "
                         "heap_allocations_after_init is not trustworthy\n",
                 result.allocation_counter_method.c_str());
  }
  if (result.heap_allocations_after_init != 0) {
    std::fprintf(stderr, "firmware_sim: warning: %llu heap allocations after Init (must be 0)\n",
                 static_cast<unsigned long long>(result.heap_allocations_after_init));
  }
}

}  // namespace trajcast::firmware_sim
