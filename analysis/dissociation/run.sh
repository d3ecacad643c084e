#!/usr/bin/env bash
# The dissociation study's runs (docs/studies/dissociation/README.md), resumable (lib.sh).
#   analysis/dissociation/run.sh [OUT]      (env: MHBS, the binary; JOBS, default 1;
#                                            SAMPLES, a folder with s1/s2/s3/sample.ckpt)
#   python3 analysis/dissociation/report.py OUT [--publish docs/studies/dissociation]
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-runs/dissociation}
mhbs=${MHBS:-build/mhbs}
jobs=${JOBS:-1}
samples=${SAMPLES:-$out/samples}
mkdir -p "$out"
source analysis/dissociation/lib.sh
prepare_samples
cases=()  # sets H and D on every sample first (criterion 1), then HA and DA (criterion 2)
for k in 1 2 3; do for mode in heating depressurisation; do for q in 0.5 0.7 0.9; do cases+=("$mode q$q a1 s$k"); done; done; done
for k in 1 2 3; do for mode in heating depressurisation; do for q in 1.1 1.3; do cases+=("$mode q$q a1 s$k"); done; done; done  # H+, D+
for k in 1 2 3; do for mode in heating depressurisation; do for a in 0.01 100; do cases+=("$mode q0.7 a$a s$k"); done; done; done
for k in 1 2 3; do for mode in heating_undrained depressurisation_undrained; do cases+=("$mode q0.7 a1 s$k"); done; done
run_case_study() {  # MODE qQ aA sK
  local mode=$1 q=${2#q} a=${3#a} k=${4#s}
  run_case "$out/${mode}_q${q}_a${a}_s${k}" "$mode" "$q" "$a" "$k" --set 'stages.hold.hold_time="8 h"'
}
export -f run_case run_case_study
export out mhbs samples
printf '%s\n' "${cases[@]}" | xargs -P "$jobs" -I{} bash -c 'run_case_study {}'
echo "$(date +%T) dissociation study done: $out" >&2
