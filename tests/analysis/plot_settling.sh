#!/usr/bin/env bash
# The settling plot script runs on a short settling run and writes a non-empty PNG.
set -euo pipefail
mhbs="$1"; src="$2"; work="$3"
py=$("$src/scripts/python-with-matplotlib") || { echo "FAIL: no python3 with matplotlib (install python3-matplotlib)"; exit 1; }
rm -rf "$work"
"$mhbs" -q run "$src/configs/settling.toml" --output "$work" --set scene.duration=0.05 --set scene.vtk_interval=0.025
"$py" "$src/analysis/plot_settling.py" "$work" -o "$work/settling.png"
test -s "$work/settling.png" || { echo "FAIL: no PNG written"; exit 1; }
# A folder that is not a settling run gets a clear error, not a traceback.
if "$py" "$src/analysis/plot_settling.py" /nonexistent 2>"$work/err.txt"; then echo "FAIL: accepted a missing run"; exit 1; fi
grep -q "not found" "$work/err.txt" || { echo "FAIL: unclear error"; cat "$work/err.txt"; exit 1; }
echo "ok"
