#!/usr/bin/env bash
# firmware_sim under valgrind memcheck on a short replay (CTest firmware_sim.valgrind_memcheck,
# label valgrind). Any memcheck error (invalid read or write, use of uninitialised values, a
# definite or indirect leak, a bad free) fails the test through --error-exitcode; so does a
# firmware_sim exit other than 0 or a report without the forecasts the replay must make.
# Exits 77 (CTest: skipped; scripts/check-skips: "needs valgrind") when valgrind is not installed
# (scripts/deps installs it). Not registered in sanitizer builds: ASan and valgrind do not mix.
# Usage: valgrind_replay.sh FIRMWARE_SIM MAKE_TEST_MODEL POSITIVE_CONTROL WORK_DIR
set -euo pipefail
sim="$1" make_model="$2" control="$3" work="$4"
valgrind="${VALGRIND:-$(command -v valgrind || true)}"
if [[ -z "$valgrind" || ! -x "$valgrind" ]]; then
  echo "SKIPPED (needs valgrind): valgrind is not installed (scripts/deps installs it)"; exit 77
fi
rm -rf "$work"
mkdir -p "$work"
cd "$work"
memcheck=(--tool=memcheck --error-exitcode=99 --leak-check=full --show-leak-kinds=definite,indirect
          --errors-for-leak-kinds=definite,indirect --track-origins=yes)
# The positive control: these options must turn a bad read and a leak into exit 99.
set +e
"$valgrind" "${memcheck[@]}" --log-file=valgrind_control.log "$control" > /dev/null
rc=$?
set -e
if [[ $rc -ne 99 ]] || ! grep -q "Invalid read of size 1" valgrind_control.log || ! grep -q "definitely lost" valgrind_control.log; then
  echo "FAIL: the positive control exited $rc under memcheck (expected 99 with an invalid read and a leak)"
  cat valgrind_control.log
  exit 1
fi
"$make_model" small small.tcm
"$make_model" paper-folded folded.tcm
# Six vehicles over 100 frames (20 fps): straight lines, one that leaves at frame 50 and one that
# arrives at frame 30, so slots are freed and reused; light fault injection adds gaps, NaN,
# duplicates, reordering and id switches (light: the paper model needs 25 observations in a row).
{
  echo "sequence,track_id,frame,cx,cy,w,h"
  for f in $(seq 0 99); do
    for v in 1 2 3 4 5 6; do
      if [[ $v -eq 5 && $f -ge 50 ]] || [[ $v -eq 6 && $f -lt 30 ]]; then continue; fi
      echo "s,$v,$f,$((100 + 40 * v + 3 * f)),$((400 - 2 * f + 7 * v)),40,30"
    done
  done
} > tracks.csv
status=0
for model in small folded; do
  # --error-exitcode 99: memcheck's verdict, apart from firmware_sim's own exit codes (0, 1, 2).
  # Memcheck replaces the allocator functions of the executable too (the allocation counter's
  # operator new and malloc), so it tracks every heap block; the counter then counts nothing and
  # firmware_sim warns that its positive control failed (a warning, exit 0; the counter has its
  # own tests outside valgrind).
  set +e
  "$valgrind" "${memcheck[@]}" --log-file="valgrind_$model.log" \
      "$sim" --model "$model.tcm" --tracks tracks.csv --report "report_$model.json" --max-vehicles 8 \
      --deadline-us 100000000 --seed 3 --drop 0.01 --nan 0.01 --duplicate 0.02 --shuffle 0.02 --id-switch 0.005 \
      --histogram-png "latency_$model.png" --quiet
  rc=$?
  set -e
  summary="$(grep -E "ERROR SUMMARY|definitely lost|indirectly lost" "valgrind_$model.log" | sed 's/^==[0-9]*== //' | tr '\n' ' ')"
  if [[ $rc -ne 0 ]]; then
    echo "FAIL: $model model: exit $rc under memcheck ($summary)"
    cat "valgrind_$model.log"
    status=1
    continue
  fi
  forecasts="$(grep -o '"forecasts": *[0-9]*' "report_$model.json" | head -1 | grep -o '[0-9]*$')"
  if [[ -z "$forecasts" || "$forecasts" -lt 50 ]]; then
    echo "FAIL: $model model: the replay made ${forecasts:-no} forecasts (expected at least 50)"
    status=1
    continue
  fi
  echo "$model model: $forecasts forecasts, memcheck clean: $summary"
done
exit $status
