#!/usr/bin/env bash
# CTest driver of the browser tests (label "browser"). Exits 77 (CTest: skipped, not passed) when
# Chromium, Node.js or puppeteer-core is missing: `scripts/deps --browser` installs them. The
# "SKIPPED (needs browser)" line is what scripts/check-skips looks for (tests/support/skip.h).
# Usage: run_browser_test.sh review|report TRAJCAST FIRMWARE_SIM WORK_DIR
set -euo pipefail
what="$1" bin="$2" sim="$3" work="$4"
here="$(cd "$(dirname "$0")" && pwd)"
chromium="${CHROMIUM:-/usr/bin/chromium}"
if [[ ! -x "$chromium" ]]; then echo "SKIPPED (needs browser): no Chromium at $chromium (scripts/deps --browser)"; exit 77; fi
if ! command -v node >/dev/null; then echo "SKIPPED (needs browser): no node (scripts/deps --browser)"; exit 77; fi
if [[ ! -d "$here/node_modules/puppeteer-core" ]]; then
  echo "SKIPPED (needs browser): puppeteer-core is not installed in $here (scripts/deps --browser)"; exit 77
fi
rm -rf "$work"
mkdir -p "$work"
cd "$work"
# A small synthetic scene: 4 windows of 51 frames, its own boxes as the detector, scored against truth.
"$bin" synth --out scene --seed 2 --frames 204 --quiet
"$bin" bootstrap --video scene/video.mp4 --sequence scene --detector labels:scene/boxes.csv --classes car,van,truck \
    --out tracks.csv --review review --truth scene/truth.csv --quiet
test -s review/review.html

if [[ "$what" == "review" ]]; then
  node "$here/review_page_test.js" review/review.html tracks.scores.json "$work"
  "$bin" review --tracks tracks.csv --decisions decisions.csv --out clean.csv --json review_stats.json
  # The "reviewer" labelled by the truth, so the review's confusion table is the scores' one.
  node -e '
    const fs = require("fs");
    const r = JSON.parse(fs.readFileSync("review_stats.json")), s = JSON.parse(fs.readFileSync("tracks.scores.json"));
    const a = r.confusion, b = s.failure_test;
    const same = ["tp", "fp", "fn", "tn"].every(k => a[k] === b[k]);
    if (!same || r.labelled !== s.tracks || r.undecided !== 0) {
      console.error("FAIL: review " + JSON.stringify(r) + " vs scores " + JSON.stringify(b)); process.exit(1);
    }
    console.log("trajcast review scored the saved file: tp " + a.tp + " fp " + a.fp + " fn " + a.fn + " tn " + a.tn +
                ", precision " + r.precision + ", recall " + r.recall + " (same as the truth scores)");'
  exit 0
fi

# report: a tiny pipeline run (small network, few epochs), then the report of all of it.
"$bin" train --tracks tracks.csv --out run --strategy all --split random --stride 50 --epochs 2 --filters 8,8 --dense 8 \
    --no-progress > train.txt
"$bin" export --checkpoint run/cnn_joint.ckpt --out model.tcm > model.inspect.txt
"$bin" inspect model.tcm >> model.inspect.txt
"$sim" --model model.tcm --tracks tracks.csv --report sim_report.json --quiet
printf 'trajcast train --tracks tracks.csv --out run ...\t0\t0\n' > commands.tsv
"$bin" report . --out report.html
MIN_IMAGES=8 node "$here/report_render_test.js" report.html "$work"
