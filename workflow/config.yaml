# trajcast workflow settings (workflow/Snakefile). Override with `--configfile my.yaml` (merged
# over this file) or `--config key=value`. Relative paths are relative to snakemake's working
# directory (`--directory`, default: where it is started).

# The CLI: a path, or a name on PATH.
trajcast: build/default/toolchain/cli/trajcast
# Every result lands here: shards/, logs/, tracks.csv, train/, model.tcm, sim_report.json, summary.*
out: results

# Videos: a list of paths, or of {path, sequence, detector} entries (sequence defaults to the file
# stem and must be unique: it names the video in the tracks CSV), and/or every .mp4/.avi/.mov/.mkv
# file in video_dir (not its subfolders).
videos: []
video_dir: ""

# Detector spec (trajcast bootstrap --detector), for every video without its own. {dir} is the
# video's folder, {stem} its file stem: "labels:{dir}/boxes.csv" for `trajcast synth` scenes.
detector: "darknet:/work/shared/data/detectors/yolo-fastest-1.1/yolo-fastest-1.1-xl.cfg:/work/shared/data/detectors/yolo-fastest-1.1/yolo-fastest-1.1-xl.weights"
classes: car,bus,truck
alpha: 25
beta: 50
max_vehicles: 3
fps: 0                 # resample every video to this rate; 0: keep each source's rate
threads: 1             # OpenCV threads per bootstrap process (one shard = one core)
shard_frames: 6000     # frames per shard, rounded up to whole windows (beta + 1); 0: one per video
bootstrap_extra: ""    # more bootstrap flags, e.g. "--mil-search 8 --conf 0.5"
retries: 2             # a failed shard is run again this many times before the workflow fails

train:
  strategy: joint      # the CNN that is exported: joint, independent or iterative
  epochs: 10
  folds: 0             # > 0: `trajcast train --folds N` (checked: fails if this trajcast has no --folds)
  extra: "--no-plots"  # more train flags, e.g. "--filters 24,32,64 --dense 64"; with fewer than
                       # 3 videos add "--split random --stride 50" (the default split by sequence needs 3)

simulate:
  fps: 20
  extra: ""

# Per-rule resources, used by a cluster (cpus -> threads; mem_mb; runtime in minutes) and by the
# local scheduler (threads, mem_mb against --resources). Slurm partition/account: in the profile.
resources:
  probe:     {cpus: 1, mem_mb: 1000, runtime: 10}
  bootstrap: {cpus: 1, mem_mb: 3000, runtime: 240}
  merge:     {cpus: 1, mem_mb: 4000, runtime: 30}
  train:     {cpus: 2, mem_mb: 8000, runtime: 600}
  export:    {cpus: 1, mem_mb: 2000, runtime: 30}
  simulate:  {cpus: 1, mem_mb: 2000, runtime: 60}
