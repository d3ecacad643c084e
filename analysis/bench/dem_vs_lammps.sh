#!/usr/bin/env bash
# DEM throughput of mhbs against LAMMPS on the same workload, side by side on this machine.
#   analysis/bench/dem_vs_lammps.sh [repeats] [mhbs binary] [disks] [steps] [settled|deposition]
# mhbs writes its settled state (default 6000 disks, a column 0.83 m tall at every size;
# settled below 1e-5 J per grain and an unbalanced force ratio of 1e-2) and a LAMMPS input (pair gran/hooke/history, 2d, the same stiffness, friction, dt, walls,
# velocities and moving top wall); both run `steps` steps (default 20 000), alternately,
# `repeats` times; the medians and their ratio are printed as JSON. "deposition" times a loose
# lattice falling under gravity instead (lists rebuilt every few steps), from rest in both.
set -euo pipefail
repeats="${1:-3}"
mhbs="${2:-build/mhbs}"
n="${3:-6000}"
steps="${4:-20000}"
workload="${5:-settled}"
command -v lmp >/dev/null || { echo "error: LAMMPS (lmp) not found; install Debian's 'lammps' package" >&2; exit 1; }
[ -x "$mhbs" ] || { echo "error: $mhbs not found; build first (scripts/dev.sh build)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mh=(); lm=()
for r in $(seq "$repeats"); do
  "$mhbs" bench dem --particles "$n" --steps "$steps" --workload "$workload" --write-lammps "$work" > "$work/mhbs.json"
  mh+=("$(grep -o '"wall_time_s": [0-9.e+-]*' "$work/mhbs.json" | awk '{print $2}')")
  (cd "$work" && lmp -in in.bench -log none > lammps.out 2>&1) || { echo "error: LAMMPS failed:" >&2; tail -5 "$work/lammps.out" >&2; exit 1; }
  lm+=("$(awk '/Loop time of/ {print $4}' "$work/lammps.out")")
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
m=$(median "${mh[@]}"); l=$(median "${lm[@]}")
# the last mhbs run's workload and memory, to read the ratio by
field() { grep -o "\"$1\": [0-9.e+-]*" "$work/mhbs.json" | head -1 | awk '{print $2}'; }
extra=""
for k in settle_steps settle_wall_time_s contacts_per_particle neighbour_rebuilds rebuild_share_of_wall_time \
         column_height_at_start_m dem_memory_bytes peak_rss_bytes; do
  v=$(field "$k"); [ -n "$v" ] && extra="$extra  \"mhbs_$k\": $v,\n"
done
awk -v m="$m" -v l="$l" -v n="$n" -v s="$steps" -v w="$workload" -v mr="${mh[*]}" -v lr="${lm[*]}" -v x="$extra" 'BEGIN {
  printf "{\n  \"workload\": \"%s, %d disks, %d steps\",\n", w, n, s;
  printf "%s", x;
  printf "  \"mhbs_wall_s\": %.4f,\n  \"lammps_wall_s\": %.4f,\n", m, l;
  printf "  \"mhbs_particle_steps_per_s\": %.4g,\n  \"lammps_particle_steps_per_s\": %.4g,\n", n*s/m, n*s/l;
  printf "  \"speedup_mhbs_over_lammps\": %.3f,\n  \"mhbs_runs_s\": \"%s\",\n  \"lammps_runs_s\": \"%s\"\n}\n", l/m, mr, lr }'
