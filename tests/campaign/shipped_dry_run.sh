#!/bin/bash
# Every shipped scene config, campaign, study and calibration file is accepted: `mhbs run --dry-run` prints
# what a config runs (and, for a CU test, its cost: more for more disks); campaign and study
# --dry-run list their cases (the count the file implies: conditions x confining pressures x
# samples) and the cost, and write no run.
#   usage: shipped_dry_run.sh <mhbs> <source dir> <work dir>
set -euo pipefail
mhbs=$1; src=$2; work=$3
rm -rf "$work"; mkdir -p "$work"
cd "$src"
fail() { echo "FAIL: $*" >&2; exit 1; }
for f in configs/*.toml; do
  case "$f" in configs/campaign_*) continue ;; esac
  n=run_$(basename "$f" .toml)
  "$mhbs" run "$f" --output "$work/$n" --dry-run > "$work/$n.json" 2> "$work/$n.log" || fail "$f: $(tail -3 "$work/$n.log")"
  grep -q '"scene": "' "$work/$n.json" || fail "$f: run --dry-run printed no scene"
  [ ! -d "$work/$n" ] || fail "$f: run --dry-run wrote a run folder"
done
est() { grep -o '"estimated_wall_time_s": [0-9.e+]*' "$work/run_$1.json" | awk '{print $2}'; }
for c in cu_reference cu_reference_24k cu_reference_96k; do [ -n "$(est $c)" ] || fail "configs/$c.toml: no cost estimate"; done
for c in sample_prep sample_prep_24k sample_prep_96k; do [ -n "$(est $c)" ] || fail "configs/$c.toml: no cost estimate"; done
awk -v a="$(est sample_prep)" -v b="$(est sample_prep_24k)" 'BEGIN { exit !(a > 0 && b > 4 * a) }' ||
  fail "the preparation's estimate does not grow with the disks: $(est sample_prep) / $(est sample_prep_24k) s"
grep -q '"particles": 24000' "$work/run_cu_reference_24k.json" || fail "cu_reference_24k.toml does not describe 24 000 disks"
grep -q '"particles": 96000' "$work/run_cu_reference_96k.json" || fail "cu_reference_96k.toml does not describe 96 000 disks"
awk -v a="$(est cu_reference)" -v b="$(est cu_reference_24k)" -v c="$(est cu_reference_96k)" 'BEGIN { exit !(a > 0 && b > 4 * a && c > 4 * b) }' ||
  fail "the CU test's estimate does not grow with the disks: $(est cu_reference) / $(est cu_reference_24k) / $(est cu_reference_96k) s"
# a bad key is refused, by name, with a non-zero exit
if "$mhbs" run configs/cu_reference.toml --dry-run --set sample.no_such_key=1 > "$work/bad.json" 2> "$work/bad.log"; then
  fail "run --dry-run accepted an unknown key"
fi
grep -q "no_such_key" "$work/bad.log" || fail "the unknown key's error does not name it: $(cat "$work/bad.log")"
# a missing sample whose preparation config is missing too is refused before anything runs, by key
if "$mhbs" run configs/cu_reference.toml --dry-run --set 'sample.checkpoint="no/such/sample.ckpt"' \
     --set 'sample.prepare="no/such/prep.toml"' > "$work/bad.json" 2> "$work/bad.log"; then
  fail "run --dry-run accepted a missing sample without a preparation config"
fi
grep -q "sample.prepare" "$work/bad.log" || fail "the missing preparation's error does not name sample.prepare: $(cat "$work/bad.log")"
# so is an unreadable sample, when the run would prepare it again
echo junk > "$work/junk.ckpt"
if "$mhbs" run configs/cu_reference.toml --output "$work/junk_run" --set "sample.checkpoint=\"$work/junk.ckpt\"" \
     --set 'sample.prepare="no/such/prep.toml"' > "$work/bad.json" 2> "$work/bad.log"; then
  fail "a run on an unreadable sample without a preparation config did not fail"
fi
grep -q "sample.prepare: .* is to be prepared" "$work/bad.log" || fail "the unreadable sample's error does not name sample.prepare: $(cat "$work/bad.log")"
# eq. 30 over a series no condition belongs to is refused, naming the key and the series there are
sed 's/^sr_series = .*/sr_series = "abc"/' configs/campaign_smoke.toml > "$work/bad_series.toml"
grep -q '^sr_series = "abc"' "$work/bad_series.toml" || fail "the smoke campaign has no sr_series line to change"
if "$mhbs" campaign "$work/bad_series.toml" --output "$work/bad_series" --dry-run > "$work/bad.log" 2>&1; then
  fail "campaign --dry-run accepted fit.sr_series naming no condition's series"
fi
grep -q "fit.sr_series: 'abc' is no condition's series (the conditions' series: saturation)" "$work/bad.log" ||
  fail "the bad series' error does not name the key and the series: $(cat "$work/bad.log")"
echo "run --dry-run: every scene config; CU test estimates $(est cu_reference) / $(est cu_reference_24k) / $(est cu_reference_96k) s at 6 000 / 24 000 / 96 000 disks"
for f in configs/campaign_*.toml configs/calibration/*_campaign.toml configs/calibration/*_truth.toml; do
  n=$(basename "$f" .toml)
  "$mhbs" campaign "$f" --output "$work/$n" --dry-run > "$work/$n.log" 2>&1 || fail "$f: $(tail -3 "$work/$n.log")"
  # the expected count from the file itself
  conds=$(grep -c '^\[conditions\.' "$f")
  press=$(grep '^confining_pressures' "$f" | tr -cd ',' | wc -c); press=$((press + 1))
  samples=$(sed -n 's/^samples *= *\([0-9]*\).*/\1/p' "$f"); samples=${samples:-1}
  want=$((conds * press * samples))
  grep -q "^campaign: $want cases -> " "$work/$n.log" || fail "$f: expected $want cases, got: $(grep '^campaign: .* cases' "$work/$n.log")"
  grep -q "^campaign: estimated cost" "$work/$n.log" || fail "$f: no cost estimate"
  [ ! -d "$work/$n/cases" ] || fail "$f: --dry-run wrote cases"
  echo "$f: $want cases"
done
for f in configs/studies/*.toml; do
  n=study_$(basename "$f" .toml)
  "$mhbs" study "$f" --output "$work/$n" --dry-run > "$work/$n.log" 2>&1 || fail "$f: $(tail -3 "$work/$n.log")"
  grep -q "estimated cost" "$work/$n.log" || fail "$f: no cost estimate"
  echo "$f: ok"
done
for f in configs/calibration/*.toml; do
  case "$f" in *_campaign.toml|*_truth.toml) continue ;; esac
  n=calibration_$(basename "$f" .toml)
  "$mhbs" calibrate "$f" --output "$work/$n" --dry-run > "$work/$n.json" 2> "$work/$n.log" || fail "$f: $(tail -3 "$work/$n.log")"
  grep -q '"estimated_wall_time_at_most_s": [0-9]' "$work/$n.json" || fail "$f: no cost estimate"
  [ ! -d "$work/$n" ] || fail "$f: --dry-run wrote its folder"
  echo "$f: ok"
done
echo ok
