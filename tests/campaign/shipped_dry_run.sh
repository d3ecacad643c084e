#!/bin/bash
# Every shipped campaign and study file is accepted: --dry-run lists its cases (the count the
# file implies: conditions x confining pressures x samples) and the cost, and writes no run.
#   usage: shipped_dry_run.sh <mhbs> <source dir> <work dir>
set -euo pipefail
mhbs=$1; src=$2; work=$3
rm -rf "$work"; mkdir -p "$work"
cd "$src"
fail() { echo "FAIL: $*" >&2; exit 1; }
for f in configs/campaign_*.toml; do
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
echo ok
