#!/usr/bin/env bash
# The dissociation follow-up's 36 runs (docs/studies/dissociation/followup.md), resumable (lib.sh).
#   analysis/dissociation/followup.sh [OUT]   (env: MHBS, the binary; JOBS, default 1; SAMPLES, a
#                                              folder with s1/s2/s3/sample.ckpt, default the study's)
#   python3 analysis/dissociation/followup.py OUT [--publish docs/studies/dissociation]
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-runs/dissociation_followup}
mhbs=${MHBS:-build/mhbs}
jobs=${JOBS:-1}
samples=${SAMPLES:-runs/dissociation/samples}
mkdir -p "$out"
source analysis/dissociation/lib.sh
prepare_samples
cases=()  # SET MODE Q A K, in the registered order
for k in 1 2 3; do for mode in heating depressurisation; do cases+=("F2 $mode 0.7 1 $k"); done; cases+=("F1 heating 0.7 1 $k"); done
for k in 1 2 3; do for mode in heating depressurisation; do cases+=("F2 $mode 0.7 0.01 $k"); done; done
for k in 1 2 3; do cases+=("F1 heating 0.7 100 $k"); done
for k in 1 2 3; do for mode in heating depressurisation; do for q in 0.8 0.9 0.95; do cases+=("F3 $mode $q 1 $k"); done; done; done
run_case_followup() {  # SET MODE Q A K
  local set=$1 mode=$2 q=$3 a=$4 k=$5
  local hold='"8 h"' cap='"10 min"' vtk='"30 min"'
  if [ "$set" = F2 ]; then
    cap='"1 h"'
    if [ "$a" = 0.01 ]; then hold='"600 h"' vtk='"24 h"'; fi
  fi
  run_case "$out/$set/${mode}_q${q}_a${a}_s${k}" "$mode" "$q" "$a" "$k" --set "stages.hold.hold_time=$hold" \
    --set "stages.hold.max_time_step=$cap" --set "scene.vtk_interval=$vtk"
}
export -f run_case run_case_followup
export out mhbs samples
printf '%s\n' "${cases[@]}" | xargs -P "$jobs" -I{} bash -c 'run_case_followup {}'
echo "$(date +%T) dissociation follow-up done: $out" >&2
