#!/usr/bin/env bash
# mhbs study end to end on a tiny settling study (2 knobs, 0.2 s of settling): study.csv with
# errors against the reference, the variant equal to the reference not run twice, a rerun
# resumes; plot_study.py draws it and prints the table; bad study files are refused.
set -euo pipefail
mhbs="$1"; src="$2"; work="$3"
py=$("$src/scripts/python-with-matplotlib") || { echo "FAIL: no python3 with matplotlib (install python3-matplotlib)"; exit 1; }
fail() { echo "FAIL: $*" >&2; exit 1; }
rm -rf "$work"; mkdir -p "$work"
cat > "$work/study.toml" <<TOML
[study]
base = "$src/configs/settling.toml"
estimate_per_run = "2 s"
set = ['scene.duration="0.2 s"', "scene.vtk_interval=0", "scene.steady_window=0.3"]
reference = ["coupling.dem_substeps=10", "fluid.integrator.rtol=1e-7"]
[knobs.coupling]
key = "coupling.dem_substeps"
values = [10, 100]
[knobs.rtol]
key = "fluid.integrator.rtol"
values = [1e-07, 1e-4]
TOML
"$mhbs" study "$work/study.toml" --output "$work/s" --jobs 2 > "$work/run1.log" 2>&1 || fail "study failed: $(tail -5 "$work/run1.log")"
"$py" - "$work/s/study.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
names = [r["variant"] for r in rows]
assert names[0] == "reference", names
assert {"coupling_10", "coupling_100", "rtol_1e-07", "rtol_0.0001"} <= set(names), names
by = {r["variant"]: r for r in rows}
assert by["coupling_10"]["status"] == "same as reference", by["coupling_10"]
assert float(by["coupling_10"]["terminal_velocity_m_s_rel_error"]) == 0.0
assert float(by["reference"]["terminal_velocity_m_s_rel_error"]) == 0.0
e = abs(float(by["coupling_100"]["terminal_velocity_m_s_rel_error"]))
# the settling study moves the terminal velocity by <= 0.02 % with the coupling interval
# (docs/studies/settling/README.md): a 1 % bound on a knob that changes it at all
assert 0 < e < 0.01, e
for r in rows:
    assert float(r["wall_time_s"]) > 0 and float(r["speedup_vs_reference"]) > 0, r
print("study.csv ok:", len(rows), "rows")
PY
"$mhbs" study "$work/study.toml" --output "$work/s" > "$work/run2.log" 2>&1 || fail "rerun failed"
grep -q "already finished; they are kept" "$work/run2.log" || fail "the rerun did not resume"
grep -q "start" "$work/run2.log" && fail "the rerun started variants again"
# --rerun starts one variant afresh and keeps its earlier folder; an unknown name is refused
first=$(cat "$work/s/cases/rtol_0.0001/summary.json")
"$mhbs" study "$work/study.toml" --output "$work/s" --rerun rtol_0.0001 > "$work/run3.log" 2>&1 || fail "--rerun failed: $(tail -5 "$work/run3.log")"
grep -q "start  *rtol_0.0001\|start rtol_0.0001" "$work/run3.log" || fail "--rerun did not start the variant: $(cat "$work/run3.log")"
ls -d "$work"/s/cases/rtol_0.0001.replaced-* > /dev/null || fail "--rerun did not keep the earlier folder"
test "$(cat "$work"/s/cases/rtol_0.0001.replaced-*/summary.json)" = "$first" || fail "the kept folder changed"
test -s "$work/s/cases/rtol_0.0001/summary.json" || fail "no new summary after --rerun"
if "$mhbs" study "$work/study.toml" --output "$work/s" --rerun nosuch 2> "$work/err3.txt"; then fail "accepted --rerun nosuch"; fi
grep -q "no such case; the cases are: .*rtol_0.0001" "$work/err3.txt" || fail "unclear --rerun error: $(cat "$work/err3.txt")"
"$py" "$src/analysis/plot_study.py" "$work/s" -o "$work/study.png" --table > "$work/table.md"
test -s "$work/study.png" || fail "no PNG"
grep -q "| coupling | 100 |" "$work/table.md" || fail "no table row"
printf '[study]\nbase = "nope.toml"\n' > "$work/bad.toml"
if "$mhbs" study "$work/bad.toml" --output "$work/b" 2> "$work/err.txt"; then fail "accepted a missing base"; fi
grep -q "study.base" "$work/err.txt" || fail "unclear error: $(cat "$work/err.txt")"
echo ok
