#!/bin/bash
# analysis/store_campaign.sh around the smoke campaign: stopped (SIGINT) after a case finished,
# the store holds that case; the campaign folder deleted and the same command run again, the
# stored cases are put back (summary and time series) and kept (not started again), the rest run,
# and the fits cover all four cases. A bad --every is refused.   usage: store.sh <mhbs> <source dir> <work dir>
set -euo pipefail
mhbs=$1; src=$2; work=$3
rm -rf "$work"; mkdir -p "$work"
cd "$src"
fail() { echo "FAIL: $*" >&2; exit 1; }
run() { analysis/store_campaign.sh "$work/store" "$work/c" --every 1 -- "$mhbs" campaign configs/campaign_smoke.toml --output "$work/c" --jobs 1; }

setsid bash -c "$(declare -f run); mhbs='$mhbs' work='$work'; run" > "$work/run1.log" 2>&1 &
pid=$!
for i in $(seq 1 600); do
  sleep 0.2
  ls "$work"/store/*/summary.json > /dev/null 2>&1 && break
done
kill -INT -- -"$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
stored=$(cd "$work/store" 2>/dev/null && ls -d -- */ | tr -d / | tr '\n' ' ')
[ -n "$stored" ] || fail "nothing stored before the stop: $(tail -3 "$work/run1.log")"
for n in $stored; do
  grep -q '"status": "completed"' "$work/store/$n/summary.json" || fail "stored $n is not a finished case"
  cp "$work/c/cases/$n/timeseries.csv" "$work/$n.timeseries.csv"
done
echo "stopped with stored: $stored"

rm -rf "$work/c"
run > "$work/run2.log" 2>&1 || fail "the second run failed: $(tail -5 "$work/run2.log")"
grep -q "store_campaign: restored" "$work/run2.log" || fail "the stored cases were not restored"
grep -q "already finished; they are kept" "$work/run2.log" || fail "the campaign did not keep the restored cases"
for n in $stored; do
  grep -q "campaign: start $n" "$work/run2.log" && fail "restored case $n was run again"
  cmp -s "$work/store/$n/summary.json" "$work/c/cases/$n/summary.json" || fail "restored case $n differs from its stored summary"
  cmp -s "$work/$n.timeseries.csv" "$work/c/cases/$n/timeseries.csv" || fail "restored case $n's time series is not the one it wrote"
done
grep -q '"finished_cases": 4' "$work/c/fits.json" || fail "the fits do not cover the four cases"
[ "$(ls -d "$work"/store/*/ | wc -l)" -eq 4 ] || fail "the store does not hold the four finished cases"

rc=0; analysis/store_campaign.sh "$work/store" "$work/c" --every x -- true 2> "$work/bad.log" || rc=$?
[ "$rc" -eq 2 ] && grep -q "whole number of seconds" "$work/bad.log" || fail "a bad --every was not refused: $(cat "$work/bad.log")"
echo ok
