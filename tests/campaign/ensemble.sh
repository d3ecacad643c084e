#!/bin/bash
# An ensemble campaign (tests/campaign/ensemble.toml: 2 samples x 2 cases): the samples are
# prepared with their own seeds, every case runs on each (cases.csv: every run's row, with the
# strain of its max u), fits.json / case_means.csv carry the
# mean and standard error over the samples (checked against the summaries), the envelope's
# uncertainty is the samples' scatter; a rerun keeps the finished samples and cases; an invalid
# sample count is refused naming the key.   usage: ensemble.sh <mhbs> <source dir> <work dir>
set -euo pipefail
mhbs=$1; src=$2; work=$3
py=python3
rm -rf "$work"; mkdir -p "$work"
cd "$src"
fail() { echo "FAIL: $*" >&2; exit 1; }

"$mhbs" campaign tests/campaign/ensemble.toml --output "$work/e" --jobs 2 > "$work/run1.log" 2>&1 \
  || fail "ensemble campaign failed: $(tail -5 "$work/run1.log")"
$py - "$work/e" <<'PY'
import csv, json, math, sys
d = sys.argv[1]
# the samples: seeds 3 and 4 (sample_small's seed, then the next), different states
s = [json.load(open(f"{d}/samples/cases/s{k}/summary.json")) for k in (1, 2)]
assert all(x["status"] == "completed" for x in s)
assert open(f"{d}/samples/cases/s1/sample.ckpt", "rb").read() != open(f"{d}/samples/cases/s2/sample.ckpt", "rb").read()
cj = json.load(open(d + "/campaign.json"))
assert cj["samples"] == 2 and cj["sample_seeds"] == [3, 4], cj
m = json.load(open(d + "/manifest.json"))
names = sorted(c["name"] for c in m["cases"])
assert names == ["S25_1MPa_s1", "S25_1MPa_s2", "S25_2MPa_s1", "S25_2MPa_s2"], names
# sample-major run order: a campaign stopped part-way has every case on its first samples
order = [c["name"] for c in m["cases"]]
assert order == ["S25_1MPa_s1", "S25_2MPa_s1", "S25_1MPa_s2", "S25_2MPa_s2"], order
peak = {}
for c in m["cases"]:
    sm = json.load(open(c["dir"] + "/summary.json"))
    assert sm["status"] == "completed"
    k = c["meta"]["sample"]
    assert sm["sample_checkpoint"].endswith(f"samples/cases/s{k}/sample.ckpt"), sm["sample_checkpoint"]
    peak[(c["meta"]["confining_pressure_eff_Pa"], k)] = sm["peak_q_Pa"]
f = json.load(open(d + "/fits.json"))
assert f["samples"] == 2 and f["finished_cases"] == 4, f["samples"]
assert f["sample_seeds"] == [3, 4], f.get("sample_seeds")  # which samples: a published fits.json pairs by them
for cm in f["case_means"]:
    a, b = peak[(cm["confining_pressure_eff_Pa"], 1)], peak[(cm["confining_pressure_eff_Pa"], 2)]
    assert cm["samples"] == 2
    assert abs(cm["peak_q_Pa"] - (a + b) / 2) <= 1e-9 * abs(a), (cm, a, b)
    assert abs(cm["peak_q_Pa_se"] - abs(a - b) / 2) <= 1e-6 * abs(a - b) + 1e-9, (cm, a, b)  # sd / sqrt(2), n = 2
rows = list(csv.DictReader(open(d + "/cases.csv")))
assert len(rows) == 4 and {r["sample"] for r in rows} == {"1", "2"}, rows
# the strain of max u is each (undrained) run's own, per row
for r in rows:
    sm = json.load(open([c["dir"] for c in m["cases"] if c["name"] == r["case"]][0] + "/summary.json"))
    want = sm["axial_strain_at_max_excess_pore_pressure"]
    assert want > 0 and float(r["axial_strain_at_max_excess_pore_pressure"]) == float("%.10g" % want), (r, want)
means = list(csv.DictReader(open(d + "/case_means.csv")))
assert len(means) == 2 and all(r["samples"] == "2" for r in means)
for r in means:
    assert abs(float(r["peak_q_Pa"]) - [x for x in f["case_means"]
               if x["confining_pressure_eff_Pa"] == float(r["confining_pressure_eff_Pa"])][0]["peak_q_Pa"]) < 1e-3
e = f["envelopes"][0]["effective"]
assert e["samples"] == 2 and "over the samples" in e["uncertainty"], e
phis = [x["phi_deg"] for x in e["per_sample"]]
assert abs(e["phi_deg"] - sum(phis) / 2) < 1e-9 and abs(e["se_phi_deg"] - abs(phis[0] - phis[1]) / 2) < 1e-9, e
print("ensemble statistics ok:", [(x["confining_pressure_eff_Pa"], x["peak_q_Pa"], x["peak_q_Pa_se"]) for x in f["case_means"]])
PY

# a rerun keeps the finished samples and cases
started=$($py -c "import json; print(json.load(open('$work/e/samples/cases/s1/summary.json'))['started'])")
"$mhbs" campaign tests/campaign/ensemble.toml --output "$work/e" --jobs 2 > "$work/run2.log" 2>&1 || fail "rerun failed"
[ "$($py -c "import json; print(json.load(open('$work/e/samples/cases/s1/summary.json'))['started'])")" = "$started" ] \
  || fail "the rerun prepared sample 1 again"
grep -q "campaign: start" "$work/run2.log" && fail "the rerun started a finished case again"
grep -q "preparing" "$work/run2.log" && fail "the rerun prepared the samples again"

# invalid sample counts are refused, naming the key
for bad in "samples = 0" "samples = 1.5" 'samples = "two"'; do
  sed "s/^samples = 2$/$bad/" tests/campaign/ensemble.toml > "$work/bad.toml"
  set +e; "$mhbs" campaign "$work/bad.toml" --output "$work/bad" --dry-run > "$work/bad.log" 2>&1; rc=$?; set -e
  [ $rc -ne 0 ] || fail "'$bad' was accepted"
  grep -q "samples" "$work/bad.log" || fail "'$bad': the error does not name samples: $(cat "$work/bad.log")"
done
sed 's|^  .sample.prepare=.*$|  '"'"'sample.prepare=""'"'"',|' tests/campaign/ensemble.toml > "$work/noprep.toml"
set +e; "$mhbs" campaign "$work/noprep.toml" --output "$work/np" --dry-run > "$work/np.log" 2>&1; rc=$?; set -e
[ $rc -ne 0 ] && grep -q "sample.prepare" "$work/np.log" || fail "an ensemble without sample.prepare was accepted: $(cat "$work/np.log")"
# a bonded case outside the hydrate stability field (283 K needs ~8 MPa in seawater) is warned
# about before anything runs, and every case carries its margin
sed 's/^back_pressure = "10 MPa"/back_pressure = "3 MPa"/' tests/campaign/ensemble.toml > "$work/unstable.toml"
"$mhbs" campaign "$work/unstable.toml" --output "$work/unstable" --dry-run > "$work/unstable.log" 2>&1 || fail "dry run failed"
grep -q "condition S25 (283 K, 3 MPa) is outside the hydrate stability field" "$work/unstable.log" \
  || fail "no stability warning: $(head -5 "$work/unstable.log")"
grep -q "hydrate_stability_margin_Pa=-" "$work/unstable.log" || fail "the cases do not carry a negative margin"
# a sample missing one of the others' cases (a campaign stopped part-way) is left out of the
# envelope, and the fits say so; with the case back, both samples count again
mv "$work/e/cases/S25_2MPa_s2/summary.json" "$work/e/s2.json"
"$mhbs" fit "$work/e" > "$work/fit_part.log" 2>&1 || fail "fit of a part-finished ensemble failed: $(cat "$work/fit_part.log")"
$py - "$work/e" <<'PY' || fail "the incomplete sample was not left out"
import json, sys
e = json.load(open(sys.argv[1] + "/fits.json"))["envelopes"][0]["effective"]
assert e["samples"] == 1 and e["left_out_samples"] == [2], e
PY
mv "$work/e/s2.json" "$work/e/cases/S25_2MPa_s2/summary.json"
"$mhbs" fit "$work/e" > /dev/null 2>&1
$py -c "import json,sys; e=json.load(open('$work/e/fits.json'))['envelopes'][0]['effective']; sys.exit(0 if e['samples'] == 2 and 'left_out_samples' not in e else 1)" \
  || fail "the complete ensemble lost a sample"
# a summary without sigma_3' in its conditions (bonds formed after the consolidation, before
# the fix of f79cbf6) is fitted with the campaign's own record of the case (manifest meta)
cp "$work/e/fits.json" "$work/fits_full.json"
cp "$work/e/cases/S25_1MPa_s1/summary.json" "$work/s1.json"
$py - "$work/e/cases/S25_1MPa_s1/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
del s["conditions"]["confining_pressure_eff_Pa"]
json.dump(s, open(sys.argv[1], "w"))
PY
"$mhbs" fit "$work/e" > "$work/fit_nos3.log" 2>&1 || fail "fit without sigma_3' in a summary failed: $(cat "$work/fit_nos3.log")"
cmp -s "$work/e/fits.json" "$work/fits_full.json" || fail "the fit without sigma_3' in a summary differs"
mv "$work/s1.json" "$work/e/cases/S25_1MPa_s1/summary.json"
echo "ensemble campaign ok"
