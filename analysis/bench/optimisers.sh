#!/usr/bin/env bash
# The optimiser comparison of docs/calibration/optimisers.md: `mhbs bench calibrate` on the
# synthetic rough misfit, at the noise levels and budgets a calibration meets, as a Markdown table.
#   analysis/bench/optimisers.sh [build/mhbs] > table.md
set -euo pipefail
mhbs=${1:-build/mhbs}
py=python3
echo "| parameters | roughness [σ] | budget | optimiser | best point: median error [σ] | within 2σ | estimate: median error [σ] | within 2σ | reported 2σ covers the truth | evaluations |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for dims in 2 4; do
  for noise in 0.3 1.0; do
    budgets="16 30"; [ "$dims" = 4 ] && budgets="30 60 100"
    for budget in $budgets; do
      "$mhbs" bench calibrate --dims "$dims" --targets $((3 * dims)) --noise "$noise" --budget "$budget" --trials 100 \
        --x-tolerance 1e-4 | $py -c "
import json, sys
d = json.load(sys.stdin)
for k, r in d['results'].items():
    print(f\"| $dims | $noise | $budget | {k} | {r['median_error_sigma']:.2f} | {r['within_2_sigma']:.0%} | \"
          f\"{r['local_model_median_error_sigma']:.2f} | {r['local_model_within_2_sigma']:.0%} | \"
          f\"{r['reported_2_sigma_covers_truth']:.0%} | {r['mean_evaluations']:.1f} |\")"
    done
  done
done
