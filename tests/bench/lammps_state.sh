#!/usr/bin/env bash
# `mhbs bench dem --write-lammps` writes a state and an input that LAMMPS runs as the same
# problem at two sizes: every grain kept (thermo's atom count, and LAMMPS stops on a lost one),
# starting from mhbs's settled state and kinetic energy; and the rebuild-heavy deposition.
set -euo pipefail
mhbs="$1"; work="$2"
if ! command -v lmp >/dev/null; then
  [ "${MHBS_REQUIRE_TEST_PACKAGES:-0}" = 1 ] && { echo "FAIL: no LAMMPS (install Debian's lammps)"; exit 1; }
  echo "skipped: no LAMMPS (lmp)"; exit 77
fi
rm -rf "$work"; mkdir -p "$work"
for n in 1500 6000; do
  "$mhbs" bench dem --particles "$n" --steps 300 --write-lammps "$work/n$n" > "$work/n$n.json"
  (cd "$work/n$n" && lmp -in in.bench -log none > out.txt 2>&1) || { echo "FAIL: LAMMPS stopped at $n disks"; tail -5 "$work/n$n/out.txt"; exit 1; }
  grep -q "Lost atoms" "$work/n$n/out.txt" && { echo "FAIL: LAMMPS lost atoms at $n disks"; exit 1; }
  # the thermo lines: step, atoms, kinetic energy; first and last
  first=$(awk '/Step +Atoms +KinEng/ {getline; print; exit}' "$work/n$n/out.txt")
  last=$(awk '/Step +Atoms +KinEng/ {f=1; next} /Loop time/ {f=0} f && NF == 3 {l=$0} END {print l}' "$work/n$n/out.txt")
  atoms0=$(echo "$first" | awk '{print $2}'); atoms1=$(echo "$last" | awk '{print $2}')
  [ "$atoms0" = "$n" ] && [ "$atoms1" = "$n" ] || { echo "FAIL: $n disks written, LAMMPS has $atoms0 then $atoms1"; exit 1; }
  ke_l=$(echo "$first" | awk '{print $3}')
  ke_m=$(grep -o '"kinetic_energy_translation_at_start_J": [0-9.e+-]*' "$work/n$n.json" | awk '{print $2}')
  # the same starting motion: LAMMPS's (translational) kinetic energy is mhbs's, to its 8 printed digits
  awk -v l="$ke_l" -v m="$ke_m" 'BEGIN { d = l - m; if (d < 0) d = -d; exit !(m > 0 && d <= 1e-7 * m) }' ||
    { echo "FAIL: $n disks: LAMMPS starts at KE $ke_l J, mhbs at $ke_m J"; exit 1; }
  echo "$n disks: LAMMPS kept $atoms1 atoms; translational KE at start $ke_l J (LAMMPS) and $ke_m J (mhbs)"
  # the timed steps start balanced, not only slow (a column held by local damping is neither)
  ufr=$(grep -o '"unbalanced_force_ratio_at_start": [0-9.e+-]*' "$work/n$n.json" | awk '{print $2}')
  lim=$(grep -o '"settled_unbalanced_force_ratio": [0-9.e+-]*' "$work/n$n.json" | awk '{print $2}')
  awk -v u="$ufr" -v l="$lim" 'BEGIN { exit !(u > 0 && u <= l) }' || { echo "FAIL: $n disks start at an unbalanced force ratio $ufr (settled: <= $lim)"; exit 1; }
  eval "h$n=$(grep -o '"column_height_at_start_m": [0-9.e+-]*' "$work/n$n.json" | awk '{print $2}')"
  eval "z$n=$(grep -o '"coordination_number_at_start": [0-9.e+-]*' "$work/n$n.json" | awk '{print $2}')"
done
# the same workload at both sizes: the same column height (the box widens as N) and the same
# contacts per grain, within 5 %
awk -v a="$h1500" -v b="$h6000" -v c="$z1500" -v d="$z6000" 'BEGIN { exit !(a > 0 && b > 0 && (a - b) ^ 2 < (0.05 * b) ^ 2 && (c - d) ^ 2 < (0.05 * d) ^ 2) }' ||
  { echo "FAIL: not the same workload: column height $h1500 / $h6000 m, coordination $z1500 / $z6000 at 1 500 / 6 000 disks"; exit 1; }
echo "same workload: column height $h1500 / $h6000 m, coordination $z1500 / $z6000 at 1 500 / 6 000 disks"
# the rebuild-heavy workload (a loose lattice falling): LAMMPS runs it and keeps every grain
"$mhbs" bench dem --workload deposition --particles 1500 --steps 3000 --write-lammps "$work/dep" > "$work/dep.json"
(cd "$work/dep" && lmp -in in.bench -log none > out.txt 2>&1) || { echo "FAIL: LAMMPS stopped on the deposition"; tail -5 "$work/dep/out.txt"; exit 1; }
last=$(awk '/Step +Atoms +KinEng/ {f=1; next} /Loop time/ {f=0} f && NF == 3 {l=$0} END {print l}' "$work/dep/out.txt")
[ "$(echo "$last" | awk '{print $2}')" = 1500 ] || { echo "FAIL: the deposition lost grains in LAMMPS: $last"; exit 1; }
grep -q '"workload": "deposition"' "$work/dep.json" || { echo "FAIL: bench dem does not say its workload"; exit 1; }
# the rebuilds' time by phase adds up to their total, which is a part of the timed steps
/usr/bin/env awk -v f="$work/dep.json" 'BEGIN {
  while ((getline line < f) > 0) {
    if (line ~ /"(binning|search|bonds|history|walls|tables)_s":/) { split(line, a, ": "); sum += a[2] + 0 }
    if (line ~ /"rebuild_wall_time_s":/) { split(line, a, ": "); tot = a[2] + 0 }
    if (line ~ /"wall_time_s":/ && line !~ /rebuild|settle/) { split(line, a, ": "); wall = a[2] + 0 }
    if (line ~ /"neighbour_rebuilds":/) { split(line, a, ": "); nr = a[2] + 0 }
  }
  d = sum - tot; if (d < 0) d = -d
  exit !(nr > 0 && tot > 0 && d <= 1e-9 + 1e-6 * tot && tot < wall) }' ||
  { echo "FAIL: the deposition's rebuild times by phase do not add up to a part of its wall time"; exit 1; }
echo "deposition: LAMMPS kept 1500 atoms"
echo ok
