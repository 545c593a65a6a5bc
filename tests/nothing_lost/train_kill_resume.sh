#!/usr/bin/env bash
# Nothing lost: `trajcast train` killed with SIGKILL at several points leaves every output of its
# run folder whole (each file is the previous version or the new one, never a part of one), and
# `--resume` continues from the last checkpoint to the same model, byte for byte, as an
# uninterrupted run; the same seed and data give a byte-identical model file.
# Usage: train_kill_resume.sh TRAJCAST WORK_DIR [KILLS]
set -uo pipefail
T=$(realpath "$1") WORK=$2 KILLS=${3:-4}
export SOURCE_DATE_EPOCH=1700000000  # the model file's provenance stamp: fixed, so bytes compare
fail() { echo "nothing_lost: FAIL: $*" >&2; exit 1; }
rm -rf "$WORK"
mkdir -p "$WORK"
cd "$WORK" || exit 1
{
  echo "sequence,track_id,frame,cx,cy,w,h"
  for q in 0 1 2 3 4 5; do for f in $(seq 0 89); do
    echo "q$q,1,$f,$((100 + (q + 1) * f + (f * f) / 40)),$((200 + q * f / 3)),40,30"
  done; done
} > tracks.csv
# Small and deterministic: one thread, a tiny CNN, no early stop, no paper row, no plots.
EPOCHS=200  # about 10 ms each here: enough for the kills to land between checkpoints
ARGS=(--tracks tracks.csv --strategy joint --epochs $EPOCHS --patience 100 --filters 8,8 --dense 16
      --threads 1 --no-paper-row --no-plots --ensemble 1)  # one checkpoint to poll (ensembles: train_tests)

train() { "$T" train "${ARGS[@]}" "$@" > /dev/null 2>&1; }
export_model() { "$T" export --checkpoint "$1/cnn_joint.ckpt" --out "$2" > /dev/null 2>&1; }

# Two uninterrupted runs: the same seed and data give the same model file.
start=$(date +%s.%N)
train --out a --seed 3 || fail "the uninterrupted run failed"
seconds_per_run=$(echo "$(date +%s.%N) - $start" | bc)
train --out b --seed 3 || fail "the second uninterrupted run failed"
export_model a a.tcm || fail "export of run a failed"
export_model b b.tcm || fail "export of run b failed"
cmp -s a.tcm b.tcm || fail "two runs with the same seed and data gave different model files"
cmp -s a/report.json b/report.json || echo "note: report.json differs between identical runs (timings)"
echo "ok   same seed and data: identical model files ($(stat -c %s a.tcm) bytes; one run ${seconds_per_run} s)"

# A seed that differs must give another model (the comparison above can fail).
train --out c --seed 4 || fail "the run with another seed failed"
export_model c c.tcm || fail "export of run c failed"
cmp -s a.tcm c.tcm && fail "another seed gave the same model file (the byte comparison proves nothing)"

# Every output is whole: JSON parses, a checkpoint loads (export reads it through its checks).
check_whole() {
  local dir=$1 f
  for f in "$dir"/*.json; do
    [[ -e "$f" ]] || continue
    python3 -c 'import json,sys; json.load(open(sys.argv[1]))' "$f" 2> /dev/null || fail "$f is not whole JSON after a kill"
  done
  if [[ -e "$dir/cnn_joint.ckpt" ]]; then
    "$T" export --checkpoint "$dir/cnn_joint.ckpt" --out "$WORK/probe.tcm" > /dev/null 2>&1 ||
      fail "$dir/cnn_joint.ckpt does not load after a kill"
  fi
}

epochs_done() {  # the checkpoint header's epochs_done ("-" before the first checkpoint); fast enough to poll
  [[ -e "$1" ]] || { echo "-"; return; }
  local e
  e=$(head -c 4096 "$1" | grep -ao '"epochs_done": *[0-9]*' | head -n 1 | grep -o '[0-9]*$')
  echo "${e:--}"
}

# Kill the resumable run at points spread over the training: each round waits until the checkpoint
# holds a later epoch (k of KILLS+1 parts of the run), then a random 0-90 ms more (so some kills land
# inside a checkpoint write), and sends SIGKILL; the next round resumes. Progress, not wall time,
# picks the points, so a loaded machine moves them only by those milliseconds.
kills=0 resumed_epochs=()
for k in $(seq 1 "$KILLS"); do
  target=$((EPOCHS * k / (KILLS + 1)))
  "$T" train "${ARGS[@]}" --seed 3 --out r --resume > /dev/null 2>&1 &
  pid=$!
  while kill -0 "$pid" 2> /dev/null; do
    e=$(epochs_done r/cnn_joint.ckpt 2> /dev/null)
    [[ "$e" =~ ^[0-9]+$ ]] && (( e >= target )) && break
    sleep 0.02
  done
  sleep "0.0$((RANDOM % 10))"
  if kill -KILL "$pid" 2> /dev/null; then kills=$((kills + 1)); fi
  wait "$pid" 2> /dev/null
  check_whole r
  done_epochs=$(epochs_done r/cnn_joint.ckpt)
  resumed_epochs+=("$done_epochs")
done
echo "ok   $kills SIGKILLs at random points; after each, every output whole; epochs done at the kills: ${resumed_epochs[*]}"
[[ $kills -ge 2 ]] || fail "only $kills of $KILLS runs were still going when killed"
mid=0
for e in "${resumed_epochs[@]}"; do [[ "$e" =~ ^[0-9]+$ ]] && (( e > 0 && e < EPOCHS )) && mid=$((mid + 1)); done
(( mid >= 1 )) || fail "no kill landed between two checkpoints (epochs done: ${resumed_epochs[*]})"
leftover=$(find r -name '.*.tmp-*' 2> /dev/null | wc -l)
echo "ok   $leftover temporary file(s) of killed writes in the run folder before the final resume"

# Resume to the end: the model is the uninterrupted run's, byte for byte.
train --out r --seed 3 --resume || fail "the final --resume failed"
export_model r r.tcm || fail "export of the resumed run failed"
left=$(find r -name '.*.tmp-*' 2> /dev/null | wc -l)
(( left == 0 )) || fail "$left temporary file(s) of the killed runs are still in the run folder after --resume"
cmp -s a.tcm r.tcm || fail "the killed-and-resumed run's model differs from the uninterrupted run's"
echo "ok   killed $kills times and resumed: the model file equals the uninterrupted run's"
