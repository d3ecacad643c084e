#!/usr/bin/env bash
# Runs the reconciliation study's 16 campaigns (configs/studies/reconcile/run<NN>.toml) in turn,
# each resumable (a stopped run continues where it was; finished cases are kept).
#   analysis/reconcile/run.sh [OUT] [RUN ...]      (env: MHBS, the binary; JOBS, default 2)
#   /usr/bin/python3 analysis/reconcile/score.py OUT   # the scorecard on every finished run
# The samples (seeds 1-3) are prepared once into OUT/samples (the contact rigidity's stiff level
# into OUT/samples_stiff, from configs/sample_prep_stiff.toml) and linked into every run. A clean
# case depends only on the pressure transfer and the contact rigidity (no bonds), so a run reuses
# (links) a finished clean case of an earlier run with the same two levels.
# Finished cases survive a lost OUT: every finished case's summary.json is copied into
# docs/studies/reconcile/cases/<run>/ (committed) every 10 min while a run goes and when it ends
# (analysis/store_campaign.sh; `run.sh --persist OUT` at any time), and put back into OUT before the
# runs start; the runner keeps a case whose summary.json says completed, and scoring needs nothing
# else of it.
set -euo pipefail
cd "$(dirname "$0")/../.."
persist_only=0
if [ "${1:-}" = "--persist" ]; then persist_only=1; shift; fi
out=${1:-runs/reconcile}
shift $(( $# > 0 ? 1 : 0 ))
store=docs/studies/reconcile/cases
sync_store() {  # each run's finished cases both ways: the store's into OUT, OUT's into the store
  local r
  for r in $( (ls -d "$store"/run* "$out"/run* 2>/dev/null || true) | xargs -rn1 basename | grep -x 'run[0-9][0-9]' | sort -u); do
    analysis/store_campaign.sh "$store/$r" "$out/$r" --no-series -- true
  done
}
if [ $persist_only -eq 1 ]; then sync_store; exit 0; fi
mhbs=${MHBS:-build/mhbs}
jobs=${JOBS:-2}
runs=("$@")
[ ${#runs[@]} -gt 0 ] || runs=(01 02 03 04 05 06 07 08 09 10 11 12 13 14 15 16)
mkdir -p "$out"
sync_store
prep() {  # prep SET_DIR CONFIG SEED
  local d="$out/$1/cases/s$3"
  [ -f "$d/sample.ckpt" ] && return 0
  mkdir -p "$out/$1/logs"
  echo "$(date +%T) preparing $1 seed $3" >&2
  "$mhbs" -q run "$2" --output "$d" --force --set "sample.seed=$3" > "$out/$1/logs/s$3.log" 2>&1
}
for k in 1 2 3; do prep samples configs/sample_prep.toml $k; prep samples_stiff configs/sample_prep_stiff.toml $k; done
levels() { sed -n "s/^run$1,\([^,]*\),[^,]*,[^,]*,\([^,]*\),.*/\1 \2/p" docs/studies/reconcile/design.csv; }
for r in "${runs[@]}"; do
  cfg=configs/studies/reconcile/run$r.toml
  dir="$out/run$r"
  read -r transfer rigidity <<< "$(levels "$r")"
  set_dir=samples; [ "$rigidity" = "6e8 N/m" ] && set_dir=samples_stiff
  mkdir -p "$dir/samples/cases" "$dir/cases"
  for k in 1 2 3; do ln -sfn "../../../$set_dir/cases/s$k" "$dir/samples/cases/s$k"; done
  for other in "$out"/run*; do  # an earlier run's finished clean cases with the same two levels
    o=${other##*/run}
    [ "$o" = "$r" ] && continue
    [ "$(levels "$o")" = "$transfer $rigidity" ] || continue
    for c in "$other"/cases/clean_*; do
      [ -e "$c" ] && [ ! -L "$c" ] && grep -q '"status": "completed"' "$c/summary.json" 2>/dev/null || continue
      [ -e "$dir/cases/${c##*/}" ] || ln -s "../../run$o/cases/${c##*/}" "$dir/cases/${c##*/}"
    done
  done
  echo "$(date +%T) run$r ($transfer, $rigidity)" >&2
  analysis/store_campaign.sh "$store/run$r" "$dir" --every 600 --no-series -- \
    "$mhbs" campaign "$cfg" --output "$dir" --jobs "$jobs" > "$dir.log" 2>&1 || echo "$(date +%T) run$r: some cases failed, see $dir.log" >&2
done
echo "$(date +%T) reconciliation runs done: $out" >&2
