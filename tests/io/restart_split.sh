#!/usr/bin/env bash
# A CU run stopped late in its shear (scene.stop_after_steps) and restarted reports the whole
# run's wall time and split, not only the part after the restart: its DEM, fluid and coupling
# seconds are at least the stopped part's, and wall_time_before_restart_s is the stopped part's
# wall time; the time series is the uninterrupted run's, at the checkpoint's coupling interval.
# With a 4th argument, the test's axial strain (0.02 by default): at 0.15 the restart comes at
# 12 %, where the reference grid of the shear start no longer holds the grains, and the restart
# must not warn of the porosity floor when the uninterrupted run did not.
#   usage: restart_split.sh <mhbs> <src> <work> [max_strain]
set -euo pipefail
mhbs="$1"; src="$2"; work="$3"; strain="${4:-0.02}"
fail() { echo "FAIL: $*" >&2; exit 1; }
py=python3; /usr/bin/python3 -c 'import json' 2>/dev/null && py=/usr/bin/python3
rm -rf "$work"; mkdir -p "$work"
args=(--set "sample.checkpoint=\"$work/sample/sample.ckpt\"" --set "sample.prepare=\"$src/configs/sample_small.toml\""
      --set 'fluid.cells=[3, 6]' --set "stages.shear.max_strain=$strain" --set "stages.shear.residual_from=$(awk "BEGIN{print 0.75*$strain}")"
      --set 'stages.shear.strain_rate="20 %/s"' --set scene.vtk_strain_interval=0)
cfg="$src/configs/cu_reference.toml"
"$mhbs" -q run "$cfg" --output "$work/full" "${args[@]}"
steps=$("$py" -c "import json,sys; a,b=(json.load(open(f)) for f in sys.argv[1:]); print(a['dem_steps']-b['dem_steps'])" \
        "$work/full/summary.json" "$work/sample/summary.json")
"$mhbs" -q run "$cfg" --output "$work/part" "${args[@]}" --set scene.stop_after_steps=$((steps * 4 / 5)) 2>/dev/null || true
cp "$work/part/summary.json" "$work/stopped.json"
grep -q '"status": "stopped"' "$work/stopped.json" || fail "the run did not stop: $(cat "$work/stopped.json")"
"$mhbs" -q run "$cfg" --output "$work/part" --restart "${args[@]}"
cmp -s "$work/full/timeseries.csv" "$work/part/timeseries.csv" || fail "the restarted run's time series differs"
# The restart runs at the checkpoint's coupling interval and says so, without a new automatic choice.
after=$(sed -n '/^restarting at/,$p' "$work/part/log.txt")
grep -q "DEM steps per fluid step, the checkpoint's" <<< "$after" || fail "the restart does not name the checkpoint's interval"
! grep -q "dem_substeps = auto" <<< "$after" || fail "the restart logs an automatic interval it does not use"
if ! grep -q "porosity_floor" "$work/full/log.txt"; then
  ! grep -q "porosity_floor" <<< "$after" || fail "the restart warns of a porosity the run never had: $(grep porosity_floor <<< "$after")"
fi
"$py" - "$work/stopped.json" "$work/part/summary.json" <<'PY' || fail "the restarted run's wall time does not cover the stopped part"
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
sa, sb = a["wall_time_split"], b["wall_time_split"]
for k in ("dem_s", "fluid_s", "coupling_s"):
    assert sb[k] >= sa[k] > 0, (k, sa[k], sb[k])
before = b["wall_time_before_restart_s"]
assert 0 < before <= a["wall_time_s"] and b["wall_time_s"] > before, (before, a["wall_time_s"], b["wall_time_s"])
print(f"ok: stopped part {a['wall_time_s']:.2f} s (DEM {sa['dem_s']:.2f} s), whole run {b['wall_time_s']:.2f} s (DEM {sb['dem_s']:.2f} s)")
PY
