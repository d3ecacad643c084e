#!/usr/bin/env bash
# analysis/rate/summarise.py on hand-made summaries: the paired differences and their standard
# errors against numbers worked out by hand, an incomplete run skipped, and the plot.
set -euo pipefail
src="$2"; work="$3"
py=$("$src/scripts/python-with-matplotlib") || { echo "FAIL: no python3 with matplotlib (install python3-matplotlib)"; exit 1; }
rm -rf "$work"; mkdir -p "$work"
put() {  # seed rate peak_q max_u [status]
  mkdir -p "$work/seed$1_rate$2"
  printf '{"status": "%s", "peak_q_Pa": %s, "max_excess_pore_pressure_Pa": %s, "axial_strain_at_peak": 0.004, "wall_time_s": 10}\n' \
    "${5:-completed}" "$3" "$4" > "$work/seed$1_rate$2/summary.json"
}
# seed 1: q +1 %, u +2 %; seed 2: q +3 %, u +2 %; seed 3: q +2 %, u +2 % at 30 against 10 %/s
put 1 10 1.0e6 5.0e5; put 1 30 1.01e6 5.1e5
put 2 10 2.0e6 5.0e5; put 2 30 2.06e6 5.1e5
put 3 10 1.5e6 5.0e5; put 3 30 1.53e6 5.1e5
put 4 30 9.9e6 9.9e6 running
out=$("$py" "$src/analysis/rate/summarise.py" "$work" --plot "$work/rate.png" 2>&1)
echo "$out"
# mean +2.00 %, SE = sd/sqrt(3) = 1/sqrt(3) = 0.577 for q; u: +2.00 +- 0.00
grep -q '| 30 | 3 | .* | +2.00 ± 0.58 | .* | +2.00 ± 0.00 |' <<< "$out" || { echo "FAIL: paired differences"; exit 1; }
grep -q 'skipped seed4_rate30: status running' <<< "$out" || { echo "FAIL: the running case was not skipped"; exit 1; }
grep -q '^strain_rate_pct_s,' "$work/rate.csv" || { echo "FAIL: rate.csv header"; exit 1; }
"$py" "$src/tests/analysis/png_check.py" "$work/rate.png"
# --against: each run against the same sample's run in another folder (here: at 10 %/s there)
other="$work/other"
mkdir -p "$other"
for k in 1 2 3; do cp -r "$work/seed${k}_rate30" "$other/"; done
put() { mkdir -p "$other/seed$1_rate$2"; printf '{"status": "completed", "peak_q_Pa": %s, "max_excess_pore_pressure_Pa": %s, "wall_time_s": 10}\n' "$3" "$4" > "$other/seed$1_rate$2/summary.json"; }
put 1 30 1.02e6 5.0e5; put 2 30 2.04e6 5.0e5; put 3 30 1.5e6 5.0e5   # q -0.98, +0.98, +2.00 %: mean 0.67, SE 0.87; u +2 % each
rm -rf "$other/seed1_rate10"
out=$("$py" "$src/analysis/rate/summarise.py" "$work" --against "$other" 2>&1)
grep -q '| 30 | 3 | .* | +0.67 ± 0.87 | .* | +2.00 ± 0.00 |' <<< "$out" || { echo "FAIL: --against pairing: $out"; exit 1; }
out=$("$py" "$src/analysis/rate/summarise.py" "$work" --against "$work" --against-rate 10 2>&1)
grep -q '| 30 | 3 | .* | +2.00 ± 0.58 | .* | +2.00 ± 0.00 |' <<< "$out" || { echo "FAIL: --against-rate: $out"; exit 1; }
# a folder without runs is an error, not an empty table
mkdir -p "$work/empty"
if "$py" "$src/analysis/rate/summarise.py" "$work/empty" 2>/dev/null; then echo "FAIL: empty folder accepted"; exit 1; fi
echo "ok"
