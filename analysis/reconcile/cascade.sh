#!/usr/bin/env bash
# The registered check of docs/studies/reconcile/cascade.md: at the default reading, T268, the
# automatic coupling interval against the coupling at every DEM step, paired on the published
# samples, sigma_3' = 1 MPa to 3 % and 3 MPa to 5 %, 10 %/s. Resumes (a finished case is kept);
# finished cases are copied into docs/studies/reconcile/cascade_cases/ (committed) and put back.
#   analysis/reconcile/cascade.sh [OUT] [SEED ...]   (env: MHBS, the binary; SAMPLES, the folder of
#                                                     s<k>/sample.ckpt, default runs/table1/samples/cases)
#   /usr/bin/python3 analysis/reconcile/cascade.py OUT
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-runs/cascade_study}
shift $(( $# > 0 ? 1 : 0 ))
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || seeds=(1 2 3)
mhbs=${MHBS:-build/mhbs}
samples=${SAMPLES:-runs/table1/samples/cases}
if [ "${CASCADE_INNER:-0}" != 1 ]; then
  mkdir -p "$out/cases"
  exec env CASCADE_INNER=1 analysis/store_campaign.sh docs/studies/reconcile/cascade_cases "$out" --every 600 -- "$0" "$out" "${seeds[@]}"
fi
for k in "${seeds[@]}"; do
  ckpt="$samples/s$k/sample.ckpt"
  [ -f "$ckpt" ] || { echo "$0: no sample $ckpt (SAMPLES=$samples)" >&2; exit 1; }
  for sig in 1 3; do
    strain=0.03; [ $sig = 3 ] && strain=0.05
    for v in auto every_step; do
      name="T268_${sig}MPa_s${k}_$v"
      d="$out/cases/$name"
      grep -qs '"status": "completed"' "$d/summary.json" && continue
      extra=(); [ $v = every_step ] && extra=(--set coupling.dem_substeps=1)
      echo "$(date +%T) start $name" >&2
      "$mhbs" -q run configs/cu_reference.toml --output "$d" --force \
        --set "sample.checkpoint=\"$ckpt\"" --set 'sample.prepare=""' \
        --set "stages.consolidate.confining_pressure=\"$sig MPa\"" \
        --set 'stages.shear.strain_rate="10 %/s"' --set "stages.shear.max_strain=$strain" \
        --set "stages.shear.residual_from=$(awk "BEGIN{print 0.8*$strain}")" \
        --set scene.vtk_strain_interval=0 --set scene.output_strain_interval=2e-5 "${extra[@]}" \
        > "$out/$name.log" 2>&1 || { echo "$0: $name failed, see $out/$name.log" >&2; exit 1; }
      echo "$(date +%T) done $name" >&2
    done
  done
done
