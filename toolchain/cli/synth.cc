// `trajcast synth`: renders a deterministic synthetic dashcam scene with ground truth into a
// directory (video.mp4 or frames/, truth.csv, boxes.csv, scene.json); see toolchain/synth/synth.h.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <string>

#include "toolchain/cli/commands.h"
#include "toolchain/synth/synth.h"

namespace trajcast::cli {
namespace {

struct SynthOptions {
  std::string out;
  synth::SceneOptions scene;
  bool quiet = false;
  bool png = false;
};

void RunSynth(const SynthOptions& o) {
  const synth::Scene scene(o.scene);
  const bool tty = ::isatty(::fileno(stderr)) != 0 && !o.quiet;
  synth::WriteOptions w;
  w.png_frames = o.png;
  w.progress = [&](int done, int total) {
    if (tty && (done % 10 == 0 || done == total)) {
      std::fprintf(stderr, "\rsynth: rendering frame %d/%d", done, total);
      if (done == total) std::fprintf(stderr, "\n");
    }
  };
  const synth::WriteResult r = synth::WriteScene(scene, o.out, w);
  size_t truth_tracks = scene.Truth().tracks.size();
  std::string candidates;
  for (const auto& v : scene.vehicles()) {
    if (v.opposite) candidates += (candidates.empty() ? "" : ",") + std::to_string(v.track_id);
  }
  std::printf("synth: wrote %s/%s (%d frames, %dx%d, %g fps)%s\n", o.out.c_str(), r.video.c_str(), scene.num_frames(),
              o.scene.width, o.scene.height, o.scene.fps, r.used_frames_fallback && !o.png ? " [PNG fallback: no mp4v writer]" : "");
  std::printf("synth: truth.csv %zu tracks, %zu rows; boxes.csv %zu rows; scene.json (sequence %s)\n", truth_tracks,
              r.truth_rows, r.box_rows, scene.sequence().c_str());
  std::printf("synth: opposite-carriageway vehicles (known failure candidates): %s\n", candidates.c_str());
}

}  // namespace

void SetupSynthCommand(CLI::App& app) {
  auto o = std::make_shared<SynthOptions>();
  CLI::App* cmd = app.add_subcommand(
      "synth", "Render a deterministic synthetic dashcam scene with ground truth (video, truth.csv, boxes.csv, scene.json)");
  cmd->add_option("--out", o->out, "Output directory (created; its scene files are replaced at the end)")->required();
  cmd->add_option("--seed", o->scene.seed, "Random seed (same seed, same scene)")->capture_default_str();
  cmd->add_option("--frames", o->scene.frames, "Number of frames")->check(CLI::Range(2, 100000))->capture_default_str();
  cmd->add_option("--vehicles", o->scene.vehicles, "Number of vehicles (a quarter, at least one, oncoming)")
      ->check(CLI::Range(2, 40))
      ->capture_default_str();
  cmd->add_option("--width", o->scene.width, "Frame width (px)")->check(CLI::Range(64, 4096))->capture_default_str();
  cmd->add_option("--height", o->scene.height, "Frame height (px)")->check(CLI::Range(64, 4096))->capture_default_str();
  cmd->add_option("--fps", o->scene.fps, "Frame rate")->check(CLI::Range(1.0, 240.0))->capture_default_str();
  cmd->add_option("--sequence", o->scene.sequence, "Sequence name in the CSVs (default synth_seed<seed>)");
  cmd->add_flag("--png", o->png, "Write frames/%06d.png instead of video.mp4");
  cmd->add_flag("--quiet", o->quiet, "No progress output");
  cmd->callback([o]() { RunSynth(*o); });
}

}  // namespace trajcast::cli
