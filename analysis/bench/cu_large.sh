#!/usr/bin/env bash
# The reference CU test on a large sample, on 1 and 2 threads, with its wall-time split:
#   analysis/bench/cu_large.sh 24k [mhbs binary] [out folder]       (or 96k)
# Prepares configs/sample_prep_<size>.toml into runs/sample_<size> (once; resumable), then runs
# configs/cu_reference_<size>.toml to 15 % on dem.threads = 1 and 2 into <out>/t1 and <out>/t2,
# each resumable (rerun the script: a finished run is kept, a stopped one continues from its
# checkpoint). Prints one JSON line per run: wall time, its split, particle-steps per second.
set -euo pipefail
size="${1:?usage: cu_large.sh 24k|96k [mhbs] [out]}"
mhbs="${2:-build/mhbs}"
out="${3:-runs/cu_large_$size}"
[ -f "configs/cu_reference_$size.toml" ] || { echo "error: no configs/cu_reference_$size.toml" >&2; exit 1; }
mkdir -p "$out"
if [ ! -f "runs/sample_$size/sample.ckpt" ]; then  # a stopped preparation continues after its last layer or stage
  if [ -f "runs/sample_$size/checkpoint.ckpt" ]; then "$mhbs" run "configs/sample_prep_$size.toml" --output "runs/sample_$size" --restart
  else "$mhbs" run "configs/sample_prep_$size.toml" --output "runs/sample_$size" --force
  fi
fi
for t in 1 2; do
  d="$out/t$t"
  if [ -f "$d/summary.json" ] && grep -q '"status": "completed"' "$d/summary.json"; then :
  elif [ -f "$d/checkpoint.ckpt" ]; then "$mhbs" run "configs/cu_reference_$size.toml" --output "$d" --restart --set dem.threads=$t
  else "$mhbs" run "configs/cu_reference_$size.toml" --output "$d" --force --set dem.threads=$t
  fi
done
py=python3; /usr/bin/python3 -c 'import json' 2>/dev/null && py=/usr/bin/python3
"$py" - "$out" "runs/sample_$size" <<'PY'
import json, sys
out, sample = sys.argv[1], sys.argv[2]
p = json.load(open(sample + "/summary.json"))
print(json.dumps({"sample": sample, "particles": p["particles"], "void_ratio": p["void_ratio"],
                  "dem_steps": p["dem_steps"], "wall_time_s": p["wall_time_s"]}))
for t in (1, 2):
    s = json.load(open(f"{out}/t{t}/summary.json"))
    sp = s["wall_time_split"]
    print(json.dumps({"run": f"{out}/t{t}", "threads": t, "status": s["status"], "particles": s["particles"],
                      "peak_q_Pa": s.get("peak_q_Pa"), "max_excess_pore_pressure_Pa": s.get("max_excess_pore_pressure_Pa"),
                      "wall_time_s": s["wall_time_s"], "wall_time_split": sp,
                      "shear_dem_particle_steps_per_s": s["particles"] * s["shear_dem_steps"] / sp["dem_s"]}))
PY
