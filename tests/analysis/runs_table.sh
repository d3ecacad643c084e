#!/usr/bin/env bash
# analysis/rate/runs_table.py on hand-made runs: the row of each completed run with sigma_3'
# and the intact bonds at peak q (the row of the largest q) and at the start; a running run
# skipped; a missing folder refused.
set -euo pipefail
src="$2"; work="$3"
py=$("$src/scripts/python-with-matplotlib") || { echo "FAIL: no python3 with matplotlib (install python3-matplotlib)"; exit 1; }
rm -rf "$work"; mkdir -p "$work/a/seed1_rate30" "$work/a/seed2_rate30"
printf '{"status": "completed", "peak_q_Pa": 2.0e6, "axial_strain_at_peak": 0.01, "max_excess_pore_pressure_Pa": 1.5e6, "residual_q_Pa": 1.0e6, "pressure_transfer": "membrane", "wall_time_s": 9}\n' \
  > "$work/a/seed1_rate30/summary.json"
printf 'axial_strain,q_Pa,sigma3_eff_Pa,bonds_intact\n0,0,1e6,100\n0.01,2.0e6,-5e5,90\n0.02,1.5e6,2e5,40\n' > "$work/a/seed1_rate30/timeseries.csv"
printf '{"status": "running"}\n' > "$work/a/seed2_rate30/summary.json"
out=$("$py" "$src/analysis/rate/runs_table.py" mem="$work/a" -o "$work/t.csv" 2>&1)
echo "$out"
grep -q '| mem | 1 | 30 | 2.0000 | 0.0100 | 1.5000 | 1.0000 | -0.5000 | 100 / 90 |' <<< "$out" || { echo "FAIL: row"; exit 1; }
grep -q 'skipped .*seed2_rate30: status running' <<< "$out" || { echo "FAIL: running run not skipped"; exit 1; }
grep -q '^variant,seed,strain_rate_pct_s,pressure_transfer,peak_q_Pa' "$work/t.csv" || { echo "FAIL: CSV header"; exit 1; }
[ "$(wc -l < "$work/t.csv")" -eq 2 ] || { echo "FAIL: CSV rows"; exit 1; }
if "$py" "$src/analysis/rate/runs_table.py" x="$work/none" -o "$work/u.csv" 2>/dev/null; then echo "FAIL: missing folder accepted"; exit 1; fi
echo ok
