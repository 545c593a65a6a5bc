#!/usr/bin/env bash
# The exported model replayed by firmware_sim on a run's test windows (scripts/test-windows) gives
# the ADE and FDE `trajcast train` reported for it, and its constant-velocity baseline the
# trainer's constant_velocity row: the runtime, the ensemble mean and the online scoring agree with
# the trainer end to end. The default CNN (a 5-member flatten ensemble) with few epochs.
# Usage: trainer_ade_match.sh TRAJCAST FIRMWARE_SIM SOURCE_DIR WORK_DIR
set -uo pipefail
T=$(realpath "$1") SIM=$(realpath "$2") SRC=$(realpath "$3") WORK=$4
fail() { echo "trainer_ade_match: FAIL: $*" >&2; exit 1; }
rm -rf "$WORK"
mkdir -p "$WORK"
cd "$WORK" || exit 1
{
  echo "sequence,track_id,frame,cx,cy,w,h"
  for q in 0 1 2 3 4 5 6; do for k in 1 2; do for f in $(seq 0 149); do
    echo "q$q,$k,$f,$((100 + (q + k) * f + (f * f) / (30 + 10 * k))),$((200 + q * f / 3 - k * f / 5)),40,30"
  done; done; done
} > tracks.csv
"$T" train --tracks tracks.csv --out run --epochs 3 --threads 1 --no-paper-row --no-plots --no-progress \
  > train.log 2>&1 || fail "train failed: $(tail -n 3 train.log)"
"$T" export --checkpoint run/cnn_joint.ckpt --out m.tcm > export.log 2>&1 || fail "export failed: $(tail -n 3 export.log)"
grep -q "ensemble of 5 members" export.log || fail "the default export is not the 5-member ensemble: $(cat export.log)"
python3 "$SRC/scripts/test-windows" run tracks.csv windows.csv > /dev/null || fail "scripts/test-windows failed"
"$SIM" --model m.tcm --tracks windows.csv --every 25 --report sim.json --quiet || fail "firmware_sim failed"
python3 - <<'PY' || exit 1
import json, sys
rep = json.load(open("run/report.json"))["methods"]
sim = json.load(open("sim.json"))
acc = sim["accuracy"]
checks = [("ADE", acc["network"]["ade"], rep["cnn_joint"]["ade"]),
          ("FDE", acc["network"]["fde"], rep["cnn_joint"]["fde"]),
          ("CV ADE", acc["constant_velocity_baseline"]["ade"], rep["constant_velocity"]["ade"])]
n = acc["network"]["ade_forecasts"]
windows = rep["cnn_joint"]["windows"]
ok = n == windows
print(f"trainer_ade_match: {n} scored forecasts, {windows} test windows")
for name, s, t in checks:
    good = abs(s - t) <= 1e-3 * max(1.0, abs(t))
    ok = ok and good
    print(f"{'ok  ' if good else 'FAIL'} {name}: firmware_sim {s:.5f} px, train {t:.5f} px")
sys.exit(0 if ok else 1)
PY
