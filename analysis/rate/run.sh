#!/usr/bin/env bash
# The rate study of the reference CU test (issue 16, target 1): the same samples (seeds) at
# several axial strain rates, to a fixed strain (peak q and max u come at ~0.4 %), so that
# each rate's effect is a paired difference on one sample. Resumable: a completed run is
# skipped.  usage: analysis/rate/run.sh OUT [STRAIN] [RATES...]   (env: MHBS, SEEDS, JOBS, and
# SET: more config overrides for every run, separated by ';', e.g. SET='fluid.cells=[5, 10]')
#   analysis/rate/run.sh runs/rate 0.03 30 10 3.333
#   /usr/bin/python3 analysis/rate/summarise.py runs/rate
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:?usage: run.sh OUT [STRAIN] [RATES...]}
strain=${2:-0.03}
shift $(( $# >= 2 ? 2 : 1 ))
rates=("$@")
[ ${#rates[@]} -gt 0 ] || rates=(30 10 3.333)
mhbs=${MHBS:-build/mhbs}
seeds=(${SEEDS:-1 2 3})
jobs=${JOBS:-2}
mkdir -p "$out"
done_run() { [ -f "$1/summary.json" ] && grep -q '"status": "completed"' "$1/summary.json"; }
for seed in "${seeds[@]}"; do
  s="$out/sample_seed$seed"
  done_run "$s" || "$mhbs" -q run configs/sample_prep.toml --output "$s" --force --set "sample.seed=$seed" \
    > "$s.log" 2>&1 || { echo "sample seed $seed failed: $s.log" >&2; exit 1; }
done
tasks=()
for rate in "${rates[@]}"; do for seed in "${seeds[@]}"; do tasks+=("$seed:$rate"); done; done
run_one() {
  local seed=${1%%:*} rate=${1##*:}
  local d="$out/seed${seed}_rate${rate}"
  local extra=() o
  IFS=';' read -ra o <<< "${SET:-}"
  for x in "${o[@]}"; do [ -n "$x" ] && extra+=(--set "$x"); done
  done_run "$d" && return 0
  echo "$(date +%T) start seed $seed rate $rate %/s" >&2
  "$mhbs" -q run configs/cu_reference.toml --output "$d" --force \
    --set "sample.checkpoint=\"$out/sample_seed$seed/sample.ckpt\"" --set 'sample.prepare=""' \
    --set "stages.shear.strain_rate=\"$rate %/s\"" --set "stages.shear.max_strain=$strain" \
    --set "stages.shear.residual_from=$(awk "BEGIN{print 0.8*$strain}")" --set scene.vtk_strain_interval=0 \
    "${extra[@]}" \
    > "$d.log" 2>&1 || echo "$(date +%T) FAILED seed $seed rate $rate: $d.log" >&2
  echo "$(date +%T) done seed $seed rate $rate %/s" >&2
}
export -f run_one done_run
export out strain mhbs SET
printf '%s\n' "${tasks[@]}" | xargs -P "$jobs" -I{} bash -c 'run_one {}'
echo "rate study complete: $out" >&2
