#!/usr/bin/env bash
# The smoke campaign through a real single-node Slurm cluster (tests/slurm/cluster.sh): the
# sample job, the case array and the finalize job run; the fits equal --backend local's; a case
# made to fail fails alone and is reported; the array cancelled midway (scancel) and
# resubmitted finishes without redoing finished cases; an ensemble (samples = 2) runs its samples
# as tasks of one array, bit for bit the local backend's.   usage: slurm_campaign.sh <mhbs> <src> <work>
set -euo pipefail
mhbs=$(realpath "$1"); src=$(realpath "$2"); work=$(realpath -m "$3")
py=python3
fail() { echo "FAIL: $*" >&2; exit 1; }
rm -rf "$work"; mkdir -p "$work"
"$src/tests/slurm/cluster.sh" start "$work/cluster" || fail "could not start a Slurm cluster on this machine (see above)"
trap '"$src/tests/slurm/cluster.sh" stop "$work/cluster" >/dev/null 2>&1 || true' EXIT
export SLURM_CONF="$work/cluster/slurm.conf"
cd "$src"

wait_idle() {  # until none of our jobs is queued or running
  for i in $(seq 1 900); do
    [ -z "$(squeue -h -o %i 2>/dev/null)" ] && return 0
    sleep 0.5
  done
  squeue; fail "Slurm jobs did not finish in 7.5 minutes"
}

# 1. end to end, and the same fits as the local backend (a sample job only when the smoke
#    campaign's sample, runs/sample_small in the source tree, does not exist yet)
sample_existed=0; [ -f runs/sample_small/sample.ckpt ] && sample_existed=1
"$mhbs" -q campaign configs/campaign_smoke.toml --output "$work/local" --jobs 2 || fail "local smoke campaign failed"
"$mhbs" campaign configs/campaign_smoke.toml --output "$work/slurm" --backend slurm --job-prefix t1 > "$work/submit1.log" 2>&1 \
  || fail "submission failed: $(cat "$work/submit1.log")"
grep -q "case array job" "$work/submit1.log" || fail "no array job submitted"
wait_idle
"$mhbs" campaign configs/campaign_smoke.toml --output "$work/slurm" --status > "$work/status1.txt"
cat "$work/status1.txt"
grep -q "^4 done, 0 running, 0 pending, 0 failed of 4" "$work/status1.txt" || fail "not all cases done through Slurm"
diff "$work/local/fits.csv" "$work/slurm/fits.csv" || fail "Slurm fits differ from the local ones"
# every case's time series, bit for bit: the backend does not change results
for c in "$work"/local/cases/*/; do
  n=$(basename "$c")
  cmp -s "$c/timeseries.csv" "$work/slurm/cases/$n/timeseries.csv" || fail "case $n: the Slurm time series differs from the local one"
  cmp -s "$c/bonds_broken.csv" "$work/slurm/cases/$n/bonds_broken.csv" || fail "case $n: the Slurm bonds_broken.csv differs"
done
$py - "$work/slurm" "$sample_existed" <<'PY'
import json, sys
m = json.load(open(sys.argv[1] + "/manifest.json"))
sample_existed = sys.argv[2] == "1"
for c in m["cases"]:
    assert c["state"] == "done", c
    assert c["slurm"]["array_job_id"] and c["slurm"]["array_index"] != "", c
    assert c["wall_time_s"] > 0
assert bool(m["slurm"]["sample_job_id"]) != sample_existed and m["slurm"]["finalize_job_id"], m["slurm"]
print("slurm manifest ok")
PY
test -s "$work/slurm/report.html" || echo "note: no report.html (no python3 with matplotlib for the finalize job)"

# 2. a case made to fail fails alone and is reported
sed -e 's|^\[conditions.S50\]|[conditions.bad]\ntemperature = "283 K"\nback_pressure = "10 MPa"\nhydrate_saturation = "25 %"\nset = ['"'"'stages.shear.strain_rate="-1 %/s"'"'"']\n\n[conditions.S50]|' \
    -e 's|confining_pressures = \["1 MPa", "2 MPa"\]|confining_pressures = ["1 MPa"]|' \
    configs/campaign_smoke.toml > "$work/bad.toml"
"$mhbs" -q campaign "$work/bad.toml" --output "$work/bad" --backend slurm --job-prefix t2 || fail "bad submission failed"
wait_idle
"$mhbs" campaign "$work/bad.toml" --output "$work/bad" --status > "$work/status2.txt"
cat "$work/status2.txt"
grep -q "^2 done, 0 running, 0 pending, 1 failed of 3" "$work/status2.txt" || fail "the bad case did not fail alone"
grep -q "^bad_1MPa.*strain_rate" "$work/status2.txt" || fail "the failed case's error is not shown"

# 3. scancel midway, resubmit: finished cases are not redone
"$mhbs" -q campaign configs/campaign_smoke.toml --output "$work/cancel" --backend slurm --job-prefix t3 --time-limit 10
for i in $(seq 1 600); do
  sleep 0.3
  n=$($py -c "import json; m=json.load(open('$work/cancel/manifest.json')); print(sum(c['state']=='done' for c in m['cases']))" 2>/dev/null || echo 0)
  [ "$n" -ge 1 ] && break
done
[ "$n" -ge 1 ] || fail "no case finished before the cancel"
scancel -n t3-cases
scancel -n t3-finalize || true
wait_idle
done_before=$($py -c "
import json; m=json.load(open('$work/cancel/manifest.json'))
print(' '.join(c['name'] for c in m['cases'] if c['state']=='done'))")
[ "$(echo $done_before | wc -w)" -lt 4 ] || echo "note: all cases finished before scancel took effect"
declare -A started
for n in $done_before; do started[$n]=$($py -c "import json; print(json.load(open('$work/cancel/cases/$n/summary.json'))['started'])"); done
"$mhbs" campaign configs/campaign_smoke.toml --output "$work/cancel" --status || true
"$mhbs" campaign configs/campaign_smoke.toml --output "$work/cancel" --backend slurm --job-prefix t4 > "$work/submit4.log" 2>&1
cat "$work/submit4.log"
wait_idle
"$mhbs" campaign configs/campaign_smoke.toml --output "$work/cancel" --status > "$work/status4.txt"
grep -q "^4 done, 0 running, 0 pending, 0 failed of 4" "$work/status4.txt" || { cat "$work/status4.txt"; fail "resubmission did not finish"; }
for n in $done_before; do
  s=$($py -c "import json; print(json.load(open('$work/cancel/cases/$n/summary.json'))['started'])")
  [ "$s" = "${started[$n]}" ] || fail "finished case $n was run again"
done
diff "$work/local/fits.csv" "$work/cancel/fits.csv" || fail "fits after cancel and resubmit differ"
for c in "$work"/local/cases/*/; do  # the cancelled cases continued from their checkpoints
  n=$(basename "$c")
  cmp -s "$c/timeseries.csv" "$work/cancel/cases/$n/timeseries.csv" || fail "case $n: time series after cancel and resubmit differs"
done

# 4. an ensemble (samples = 2): one preparation job prepares both samples, every sample's cases
#    run as tasks of the same array; samples and results bit for bit those of the local backend
"$mhbs" -q campaign tests/campaign/ensemble.toml --output "$work/ens_local" --jobs 2 || fail "local ensemble campaign failed"
"$mhbs" campaign tests/campaign/ensemble.toml --output "$work/ens_slurm" --backend slurm --job-prefix t5 > "$work/submit5.log" 2>&1 \
  || fail "ensemble submission failed: $(cat "$work/submit5.log")"
grep -q "sample preparation job" "$work/submit5.log" || fail "no sample preparation job for the ensemble"
grep -q "tasks 0,1,2,3" "$work/submit5.log" || fail "the ensemble's 4 cases are not one array: $(cat "$work/submit5.log")"
wait_idle
"$mhbs" campaign tests/campaign/ensemble.toml --output "$work/ens_slurm" --status > "$work/status5.txt"
grep -q "^4 done, 0 running, 0 pending, 0 failed of 4" "$work/status5.txt" || { cat "$work/status5.txt"; fail "the ensemble did not finish through Slurm"; }
for k in 1 2; do
  cmp -s "$work/ens_local/samples/cases/s$k/sample.ckpt" "$work/ens_slurm/samples/cases/s$k/sample.ckpt" \
    || fail "sample $k prepared by Slurm differs from the local one"
done
for c in "$work"/ens_local/cases/*/; do
  n=$(basename "$c")
  cmp -s "$c/timeseries.csv" "$work/ens_slurm/cases/$n/timeseries.csv" || fail "ensemble case $n: the Slurm time series differs"
done
diff "$work/ens_local/fits.csv" "$work/ens_slurm/fits.csv" || fail "ensemble fits differ between Slurm and local"
diff "$work/ens_local/case_means.csv" "$work/ens_slurm/case_means.csv" || fail "ensemble case means differ between Slurm and local"
$py - "$work/ens_slurm" <<'PY'
import json, sys
m = json.load(open(sys.argv[1] + "/manifest.json"))
tasks = sorted((c["meta"]["sample"], c["slurm"]["array_index"]) for c in m["cases"])
assert [t[0] for t in tasks] == [1, 1, 2, 2], tasks
assert len({c["slurm"]["array_job_id"] for c in m["cases"]}) == 1, "the samples' cases are not one array job"
f = json.load(open(sys.argv[1] + "/fits.json"))
assert f["samples"] == 2 and f["finished_cases"] == 4, (f["samples"], f["finished_cases"])
print("slurm ensemble ok")
PY
# 5. mhbs calibrate through Slurm: every evaluation an array (and, first, the samples' job); the
#    calibration waits for each and gives the local backend's evaluations bit for bit
#    (on tests/slurm/cal_campaign.toml: one sample, to 2 %; the campaign is not what is tested here)
cat > "$work/cal.toml" <<TOML
[calibration]
campaign = "$src/tests/slurm/cal_campaign.toml"
max_evaluations = 3
held_out = ["S50"]
[parameters.strength_factor]
key = "dem.bonds.strength_factor"
min = 0.5
max = 2.0
start = 1.0
[targets.peak_1]
condition = "S25"
confining_pressure = "1 MPa"
quantity = "peak_q_Pa"
value = 1.12e6
uncertainty = 5e4
[targets.peak_2]
condition = "S25"
confining_pressure = "2 MPa"
quantity = "peak_q_Pa"
value = 1.18e6
uncertainty = 5e4
[targets.held]
condition = "S50"
confining_pressure = "1 MPa"
quantity = "peak_q_Pa"
value = 1.39e6
uncertainty = 5e4
TOML
"$mhbs" -q calibrate "$work/cal.toml" --output "$work/cal_local" --jobs 2 || fail "local calibration failed"
"$mhbs" calibrate "$work/cal.toml" --output "$work/cal_slurm" --backend slurm --job-prefix t6 --poll 1 > "$work/cal_slurm.log" 2>&1 \
  || fail "Slurm calibration failed: $(tail -5 "$work/cal_slurm.log")"
grep -q "case array job" "$work/cal_slurm.log" || fail "the calibration submitted no array"
$py - "$work/cal_local" "$work/cal_slurm" <<'PY'
import json, sys
a, b = (json.load(open(d + "/calibration.json")) for d in sys.argv[1:3])
strip = lambda e: {k: v for k, v in e.items() if k != "wall_time_s"}
assert a["state"] == b["state"] == "finished"
assert len(a["evaluations"]) == len(b["evaluations"]) >= 6, (len(a["evaluations"]), len(b["evaluations"]))
for x, y in zip(a["evaluations"], b["evaluations"]):
    assert strip(x) == strip(y), (x["name"], "differs between the backends")
assert a["best"]["parameters"] == b["best"]["parameters"]
m = json.load(open(sys.argv[2] + "/evaluations/e001/manifest.json"))
assert m["slurm"]["array_job_id"] and m["slurm"]["finalize_job_id"], m.get("slurm")
print("slurm calibration ok:", len(b["evaluations"]), "evaluations, estimate", b["best"]["parameters"])
PY
echo "slurm campaign ok"
