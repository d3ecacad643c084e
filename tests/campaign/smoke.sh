#!/bin/bash
# The smoke campaign (configs/campaign_smoke.toml) end to end: 4 cases with --jobs 2, the
# manifest, the fits; killed (SIGKILL of the whole process group) mid-run and rerun: it
# finishes without redoing finished cases; a second campaign on the folder while the first runs
# is refused; a case with an invalid config fails alone, with its error in the manifest.   usage: smoke.sh <mhbs> <source dir> <work dir>
set -euo pipefail
mhbs=$1; src=$2; work=$3
py=python3
rm -rf "$work"; mkdir -p "$work"
cd "$src"
fail() { echo "FAIL: $*" >&2; exit 1; }

# 1. killed mid-run: start in its own process group, kill it hard once a case has finished
setsid "$mhbs" campaign configs/campaign_smoke.toml --output "$work/c" --jobs 2 > "$work/run1.log" 2>&1 &
pid=$!
for i in $(seq 1 600); do
  sleep 0.2
  [ -f "$work/c/manifest.json" ] || continue
  if $py -c "import json,sys; m=json.load(open('$work/c/manifest.json')); c=m['counts']; sys.exit(0 if c['done']>=1 and c['running']>=1 else 1)" 2>/dev/null; then
    break
  fi
done
# while it runs, a second campaign on the same folder is refused, naming the running one
rc=0; "$mhbs" campaign configs/campaign_smoke.toml --output "$work/c" --jobs 2 > "$work/second.log" 2>&1 || rc=$?
[ "$rc" -ne 0 ] || fail "a second campaign on the running folder was not refused: $(tail -3 "$work/second.log")"
grep -q "another mhbs is running on $work/c (pid $pid)" "$work/second.log" || fail "the refusal does not name the running campaign: $(cat "$work/second.log")"
kill -KILL -- -"$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
done_before=$($py -c "
import json; m=json.load(open('$work/c/manifest.json'))
print(' '.join(c['name'] for c in m['cases'] if c['state']=='done'))")
[ -n "$done_before" ] || fail "no case had finished before the kill (run1.log: $(tail -3 "$work/run1.log"))"
declare -A started
for n in $done_before; do started[$n]=$($py -c "import json; print(json.load(open('$work/c/cases/$n/summary.json'))['started'])"); done
echo "killed with finished: $done_before"

# 2. rerun: resumes, keeps the finished cases, completes all four and fits
"$mhbs" campaign configs/campaign_smoke.toml --output "$work/c" --jobs 2 > "$work/run2.log" 2>&1 || fail "rerun failed: $(tail -5 "$work/run2.log")"
grep -q "already finished; they are kept" "$work/run2.log" || fail "rerun did not report the kept cases"
for n in $done_before; do
  s=$($py -c "import json; print(json.load(open('$work/c/cases/$n/summary.json'))['started'])")
  [ "$s" = "${started[$n]}" ] || fail "finished case $n was run again"
  grep -q "campaign: start $n" "$work/run2.log" && fail "finished case $n was started again"
done
$py - "$work/c" <<'PY'
import json, sys, math
d = sys.argv[1]
m = json.load(open(d + "/manifest.json"))
assert m["state"] == "finished", m["state"]
assert m["counts"]["done"] == 4 and m["counts"]["failed"] == 0, m["counts"]
for c in m["cases"]:
    s = json.load(open(c["dir"] + "/summary.json"))
    assert s["status"] == "completed", (c["name"], s["status"])
    assert c["wall_time_s"] > 0 and c["attempts"] >= 1, c
    assert s["conditions"]["S_Hb"] == c["meta"]["S_Hb"]
    assert s["conditions"]["confining_pressure_eff_Pa"] == c["meta"]["confining_pressure_eff_Pa"]
f = json.load(open(d + "/fits.json"))
assert f["finished_cases"] == 4
assert len(f["envelopes"]) == 2
# each envelope through its two peak states: q = p sin(phi) + c cos(phi), p' or p - back
# pressure; two 400-disk points need not form an envelope (|dq/dp| >= 1), and then the fit
# must say so instead of returning a number
fitted = 0
for e in f["envelopes"]:
    pts = sorted((p["p_eff_at_peak_Pa"], p["p_total_at_peak_minus_back_pressure_Pa"], p["peak_q_Pa"])
                 for p in f["peaks"] if p["condition"] == e["condition"])
    assert len(pts) == 2, pts
    for k, col in (("effective", 0), ("total", 1)):
        slope = (pts[1][2] - pts[0][2]) / (pts[1][col] - pts[0][col])
        if abs(slope) >= 1:
            assert "not a sine" in e[k]["error"], e
            continue
        fitted += 1
        phi = math.radians(e[k]["phi_deg"])
        assert abs(math.sin(phi) - slope) < 1e-9, (e, slope)
        assert abs(pts[0][col] * math.sin(phi) + e[k]["c_Pa"] * math.cos(phi) - pts[0][2]) < 1e-6 * pts[0][2], e
assert fitted >= 2, "fewer than two envelopes fitted"
sr = f["santamarina_ruppel"]
assert "error" not in sr and sr["points"] == 4 and math.isfinite(sr["a"]), sr
rows = open(d + "/fits.csv").read().splitlines()
assert rows[0] == "fit,condition,parameter,value,std_error,unit,r2,points", rows[0]
assert len(rows) == 1 + 2 * fitted + 5, len(rows)  # header, phi and c of each fitted envelope, SR a b c q_maxc b_q_maxc
print("manifest, summaries and fits ok")
PY
fit_out=$("$mhbs" fit "$work/c")  # not piped into grep -q: its exit would SIGPIPE the writer under pipefail
grep -q "Santamarina-Ruppel" <<< "$fit_out" || fail "mhbs fit printed no fit"

# 3. an invalid case fails alone, its error in the manifest, the other cases finish
sed -e 's|^\[conditions.S50\]|[conditions.bad]\nset = ['"'"'stages.shear.strain_rate="-1 %/s"'"'"']\n\n[conditions.S50]|' \
    -e 's|confining_pressures = \["1 MPa", "2 MPa"\]|confining_pressures = ["1 MPa"]|' \
    configs/campaign_smoke.toml > "$work/bad.toml"
# the bad condition needs its own temperature etc.: copy S25's
$py - "$work/bad.toml" <<'PY'
import sys
p = sys.argv[1]; s = open(p).read()
s = s.replace("[conditions.bad]\n", "[conditions.bad]\ntemperature = \"283 K\"\nback_pressure = \"10 MPa\"\nhydrate_saturation = \"25 %\"\n")
open(p, "w").write(s)
PY
set +e
"$mhbs" campaign "$work/bad.toml" --output "$work/bad" --jobs 2 > "$work/bad.log" 2>&1
rc=$?
set -e
[ $rc -eq 1 ] || fail "a campaign with a failed case should exit 1, got $rc: $(tail -5 "$work/bad.log")"
$py - "$work/bad" <<'PY'
import json, sys
m = json.load(open(sys.argv[1] + "/manifest.json"))
st = {c["name"]: c for c in m["cases"]}
assert st["bad_1MPa"]["state"] == "failed", st["bad_1MPa"]
err = st["bad_1MPa"]["error"] or ""
assert "strain_rate" in err, err
assert st["S25_1MPa"]["state"] == "done" and st["S50_1MPa"]["state"] == "done", m["counts"]
print("invalid case failed alone:", err)
PY
grep -q "failed case bad_1MPa" "$work/bad.log" || fail "the failed case is not reported at the end"
echo "smoke campaign ok"
