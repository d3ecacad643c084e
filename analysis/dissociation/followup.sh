#!/usr/bin/env bash
# The dissociation follow-up's 36 runs (docs/studies/dissociation/followup.md), resumable (lib.sh).
#   analysis/dissociation/followup.sh [OUT]   (env: MHBS, the binary; JOBS, default 1; SAMPLES, a
#                                              folder with s1/s2/s3/sample.ckpt, default the study's)
#   python3 analysis/dissociation/followup.py OUT [--publish docs/studies/dissociation]
# A finished run survives a lost OUT: its summary.json and timeseries.csv (gzipped) go into
# docs/studies/dissociation/followup_runs/ (committed) as it ends, and back into OUT before the
# runs start; run_case keeps a run whose summary says completed, and followup.py reads only those.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-runs/dissociation_followup}
store=docs/studies/dissociation/followup_runs
mhbs=${MHBS:-build/mhbs}
jobs=${JOBS:-1}
samples=${SAMPLES:-runs/dissociation/samples}
mkdir -p "$out"
for s in "$store"/*/*/summary.json; do  # restore
  [ -e "$s" ] || continue
  c=${s%/summary.json}; dst="$out/${c#"$store"/}"
  [ -e "$dst/summary.json" ] && continue
  mkdir -p "$dst" && gunzip -c "$c/timeseries.csv.gz" > "$dst/timeseries.csv" && cp "$s" "$dst/summary.json"
  echo "$(date +%T) restored ${c#"$store"/} from $store" >&2
done
source analysis/dissociation/lib.sh
prepare_samples
cases=()  # SET MODE Q A K, in the registered order
for k in 1 2 3; do for mode in heating depressurisation; do cases+=("F2 $mode 0.7 1 $k"); done; cases+=("F1 heating 0.7 1 $k"); done
for k in 1 2 3; do for mode in heating depressurisation; do cases+=("F2 $mode 0.7 0.01 $k"); done; done
for k in 1 2 3; do cases+=("F1 heating 0.7 100 $k"); done
for k in 1 2 3; do for mode in heating depressurisation; do for q in 0.8 0.9 0.95; do cases+=("F3 $mode $q 1 $k"); done; done; done
# runs published in followup_cases.csv whose folders were lost keep their published numbers
# (followup.py reads them), so they are not run again
published=$(python3 analysis/dissociation/followup.py --published-keys)
run_case_followup() {  # SET MODE Q A K
  local set=$1 mode=$2 q=$3 a=$4 k=$5
  if grep -qxF "$*" <<< "$published" && [ ! -e "$out/$set/${mode}_q${q}_a${a}_s${k}" ]; then return 0; fi
  local hold='"8 h"' cap='"10 min"' vtk='"30 min"'
  if [ "$set" = F2 ]; then
    cap='"1 h"'
    if [ "$a" = 0.01 ]; then hold='"600 h"' vtk='"24 h"'; fi
  fi
  run_case "$out/$set/${mode}_q${q}_a${a}_s${k}" "$mode" "$q" "$a" "$k" --set "stages.hold.hold_time=$hold" \
    --set "stages.hold.max_time_step=$cap" --set "scene.vtk_interval=$vtk"
  local dir="$out/$set/${mode}_q${q}_a${a}_s${k}" dst="$store/$set/${mode}_q${q}_a${a}_s${k}"
  if grep -q '"status": "completed"' "$dir/summary.json" 2>/dev/null && [ ! -e "$dst/summary.json" ]; then
    mkdir -p "$dst" && gzip -9nc "$dir/timeseries.csv" > "$dst/timeseries.csv.gz" && cp "$dir/summary.json" "$dst/"
  fi
}
export -f run_case run_case_followup
export out mhbs samples store published
printf '%s\n' "${cases[@]}" | xargs -P "$jobs" -I{} bash -c 'run_case_followup {}'
echo "$(date +%T) dissociation follow-up done: $out" >&2
