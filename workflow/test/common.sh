# Shared by workflow/test/local_test and scripts/slurm-test (sourced, not run).
# Two synthetic scenes, a workflow config for them, and the reference tracks: each scene
# bootstrapped whole in one process, merged.

# make_scenes TC DIR: scenes DIR/scene{1,2} (480x270, 20 fps, 300 and 260 frames).
make_scenes() {
  local tc="$1" dir="$2"
  "$tc" synth --out "$dir/scene1" --seed 1 --frames 300 --width 480 --height 270 --quiet
  "$tc" synth --out "$dir/scene2" --seed 2 --frames 260 --width 480 --height 270 --quiet
}

# The bootstrap settings every run here uses (the workflow's config and the reference alike).
BOOT_SETTINGS=(--classes car,van,truck --alpha 10 --beta 20 --max-vehicles 3 --threads 1)

# write_config TC DIR OUT: DIR/config.yaml for the two scenes, results in OUT (shards of 63
# frames = 3 windows of 21: 5 shards for scene1, 5 for scene2), a small network so training
# takes seconds.
write_config() {
  local tc="$1" dir="$2" out="$3"
  cat > "$dir/config.yaml" <<EOF
trajcast: $tc
out: $out
videos:
  - {path: $dir/scene1/video.mp4, sequence: scene1}
  - {path: $dir/scene2/video.mp4, sequence: scene2}
detector: "labels:{dir}/boxes.csv"
classes: car,van,truck
alpha: 10
beta: 20
max_vehicles: 3
threads: 1
shard_frames: 63
retries: 1
train:
  strategy: joint
  epochs: 2
  folds: 0
  extra: "--no-plots --filters 8,16 --dense 16 --seed 1 --split random --stride 50"  # 2 scenes: too few to split by sequence (random: non-overlapping windows)
simulate:
  fps: 20
  extra: ""
resources:
  probe:     {cpus: 1, mem_mb: 500, runtime: 5}
  bootstrap: {cpus: 1, mem_mb: 1000, runtime: 10}
  merge:     {cpus: 1, mem_mb: 500, runtime: 5}
  train:     {cpus: 1, mem_mb: 2000, runtime: 10}
  export:    {cpus: 1, mem_mb: 500, runtime: 5}
  simulate:  {cpus: 1, mem_mb: 500, runtime: 5}
EOF
}

# reference_tracks TC DIR: DIR/reference.csv, each scene bootstrapped whole, then merged.
reference_tracks() {
  local tc="$1" dir="$2" s
  for s in 1 2; do
    "$tc" bootstrap --video "$dir/scene$s/video.mp4" --sequence "scene$s" --detector "labels:$dir/scene$s/boxes.csv" \
        "${BOOT_SETTINGS[@]}" --quiet --out "$dir/whole$s.csv" --provenance "$dir/whole$s.provenance.json" > /dev/null
  done
  "$tc" merge --require-complete --out "$dir/reference.csv" "$dir/whole1.csv" "$dir/whole2.csv" > /dev/null
}
