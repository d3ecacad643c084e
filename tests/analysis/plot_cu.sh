#!/usr/bin/env bash
# plot_cu.py draws a short undrained run (small sample) and refuses a folder that is not one.
set -euo pipefail
mhbs="$1"; src="$2"; work="$3"
py=$("$src/scripts/python-with-matplotlib") || { echo "FAIL: no python3 with matplotlib (install python3-matplotlib)"; exit 1; }
rm -rf "$work"; mkdir -p "$work"
"$mhbs" -q run "$src/configs/sample_small.toml" --output "$work/sample"
"$mhbs" -q run "$src/configs/cu_clean.toml" --output "$work/cu" \
  --set "sample.checkpoint=\"$work/sample/sample.ckpt\"" --set 'sample.prepare=""' \
  --set 'fluid.cells=[3, 4]' --set stages.shear.max_strain=0.005 --set stages.shear.residual_from=0.004 \
  --set 'stages.shear.strain_rate="20 %/s"' --set scene.vtk_strain_interval=0
"$py" "$src/analysis/plot_cu.py" "$work/cu" "$work/cu" -o "$work/cu.png"
test -s "$work/cu.png" || { echo "FAIL: no PNG written"; exit 1; }
if "$py" "$src/analysis/plot_cu.py" "$work/sample" 2>"$work/err.txt"; then echo "FAIL: accepted a sample folder"; exit 1; fi
grep -q "not a biaxial run" "$work/err.txt" || { echo "FAIL: unclear error"; cat "$work/err.txt"; exit 1; }
echo "ok"
