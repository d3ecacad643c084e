#!/usr/bin/env bash
# plot_consolidation.py draws a reduced consolidation run.
set -euo pipefail
mhbs="$1"; src="$2"; work="$3"
py=$("$src/scripts/python-with-matplotlib") || { echo "FAIL: no python3 with matplotlib (install python3-matplotlib)"; exit 1; }
rm -rf "$work"
"$mhbs" -q run "$src/configs/consolidation_1d.toml" --output "$work" --set column.particles=40 \
  --set 'fluid.cells=[1, 10]' --set scene.final_tv=0.3 --set load.increments=2 \
  --set 'load.max_time_per_increment="5 ms"' --set scene.vtk_tv=0
"$py" "$src/analysis/plot_consolidation.py" "$work" -o "$work/c.png"
test -s "$work/c.png" || { echo "FAIL: no PNG written"; exit 1; }
echo "ok"
