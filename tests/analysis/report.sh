#!/usr/bin/env bash
# report.py and plot_bonds.py on the smoke campaign (fixture of the campaign test): figures and a self-contained
# report.html with our fits beside the manuscript's and every finding given a verdict with its numbers; it
# refuses a folder that is not a campaign; in chromium (when installed) the page renders.
set -euo pipefail
src="$1"; campaign="$2"; work="$3"
py=$("$src/scripts/python-with-matplotlib") || { echo "FAIL: no python3 with matplotlib (install python3-matplotlib)"; exit 1; }
rm -rf "$work"; mkdir -p "$work"
"$py" "$src/analysis/report.py" "$campaign" -o "$work/report.html" > "$work/out.txt"
cat "$work/out.txt"
"$py" - "$work/report.html" "$campaign" <<'PY'
import re, sys, os
h = open(sys.argv[1]).read()
imgs = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', h)
assert len(imgs) >= 3, f"only {len(imgs)} embedded figures"
assert "src=\"http" not in h and "src=\"file" not in h, "the report is not self-contained"
import json
fits = json.load(open(os.path.join(sys.argv[2], "fits.json")))
def g3(v): return f"{v:.3g}"
# our fitted values, as the report prints them (not the manuscript's constants it always prints)
sr = fits["santamarina_ruppel"]
for k in ("a", "c"):
    assert g3(sr[k]) in h, f"our Santamarina-Ruppel {k} = {g3(sr[k])} is not in the report"
assert g3(sr["b_q_maxc_Pa"] / 1e6) in h, "our b q_max,c is not in the report"
for env in fits["envelopes"]:
    for kind in ("effective", "total"):
        if "phi_deg" in env.get(kind, {}):
            assert g3(env[kind]["phi_deg"]) in h, f"{env['condition']} {kind} phi {g3(env[kind]['phi_deg'])} missing"
verdicts = re.findall(r'<span class="(reproduced|contradicted|not-resolved|insufficient-data)">', h)
assert len(verdicts) >= 18, len(verdicts)
# one sample: a paired comparison has no standard error, so nothing is decided from it (each
# verdict kind is reached on synthetic ensembles in findings_test.py); the smoke campaign's data
# do form the saturation comparisons
assert "one sample: no standard error" in h
assert "peak q, highest S_Hb relative to lowest (S50 vs S25)" in h, "the saturation comparison is missing"
assert "not-resolved" in verdicts and "insufficient-data" in verdicts, sorted(set(verdicts))
for f in ("series_saturation.png", "peak_vs_SHb.png", "phi_c_vs_SHb.png"):
    assert os.path.getsize(os.path.join(sys.argv[2], "figures", f)) > 10000, f
print("report ok:", len(imgs), "figures,", len(verdicts), "findings")
PY
# --publish: what docs/table1 holds (report, figures, tables, results.md with the same verdicts as the page)
"$py" "$src/analysis/report.py" "$campaign" -o "$work/report2.html" --publish "$work/pub" --markdown "$work/f.md" > /dev/null
"$py" - "$work/pub" "$work/report.html" "$work/f.md" <<'PY'
import os, re, sys
d = sys.argv[1]
for f in ("report.html", "fits.csv", "fits.json", "cases.csv", "case_means.csv", "results.md", "figures/peak_vs_SHb.png"):
    assert os.path.getsize(os.path.join(d, f)) > 0, f
md = open(os.path.join(d, "results.md")).read()
h = open(sys.argv[2]).read()
rows = re.findall(r"^\| (§[^|]*|lab:[^|]*) \| (reproduced|contradicted|not resolved|insufficient data) \|", md, re.M)
page = re.findall(r'<span class="(reproduced|contradicted|not-resolved|insufficient-data)">', h)
assert [v for _, v in rows] == [v.replace("-", " ") for v in page], (rows, page)
assert "| condition | S_Hb [%] | points | φ' [deg] | [M] φ' |" in md and "Wall time of the finished tests" in md
# what would move a finding, beside each one not reproduced (findings.LEVERS)
assert "what would move it" in md and "what would move it" in h
assert "pressure_transfer" in md, "no lever shown for the smoke campaign's unresolved findings"
assert open(sys.argv[3]).read() in md, "--markdown is not the tables of results.md"
print("publish ok:", len(rows), "findings in results.md")
PY
# --variant: a switch variant on the same sample beside the programme (here the campaign itself:
# every paired difference is zero), in the page and in the Markdown tables
"$py" "$src/analysis/report.py" "$campaign" -o "$work/report5.html" --variant "$campaign" --markdown "$work/v.md" > /dev/null
for f in "$work/report5.html" "$work/v.md"; do
  grep -q "Switch variant" "$f" || { echo "FAIL: no switch-variant section in $f"; exit 1; }
  grep -q "Peak q from the lowest to the highest" "$f" || { echo "FAIL: no σ3' trend table in $f"; exit 1; }
done
grep -q '^| S50 | 1 | 1 | .* | +0.00 | +0.00 | ' "$work/v.md" || { echo "FAIL: the self-comparison is not zero"; cat "$work/v.md"; exit 1; }
if "$py" "$src/analysis/report.py" "$campaign" -o "$work/report6.html" --variant "$src/configs" 2>"$work/err3.txt"; then
  echo "FAIL: a variant folder that is not a campaign was accepted"; exit 1; fi
grep -q "fits.json not found" "$work/err3.txt" || { echo "FAIL: unclear --variant error"; cat "$work/err3.txt"; exit 1; }
# --readme: the tables go between the markers, the rest of the file stays; no markers: a clear error
printf 'head\n<!-- table1:begin -->\nold\n<!-- table1:end -->\ntail\n' > "$work/R.md"
"$py" "$src/analysis/report.py" "$campaign" -o "$work/report3.html" --readme "$work/R.md" > /dev/null
[ "$(head -1 "$work/R.md")" = head ] && [ "$(tail -1 "$work/R.md")" = tail ] && ! grep -qx old "$work/R.md" \
  && grep -q "what would move it" "$work/R.md" || { echo "FAIL: --readme did not replace the marked block"; cat "$work/R.md"; exit 1; }
printf 'no markers\n' > "$work/R2.md"
if "$py" "$src/analysis/report.py" "$campaign" -o "$work/report4.html" --readme "$work/R2.md" > /dev/null 2> "$work/err2.txt"; then
  echo "FAIL: --readme accepted a file without markers"; exit 1; fi
grep -q "table1:begin" "$work/err2.txt" || { echo "FAIL: unclear --readme error"; cat "$work/err2.txt"; exit 1; }
# plot_bonds.py on a bonded case of the same campaign ([M] Fig. 11)
"$py" "$src/analysis/plot_bonds.py" "$campaign/cases/S50_1MPa" --strains 0.01 0.05 -o "$work/bonds.png" | tee "$work/bonds.txt"
test -s "$work/bonds.png" || { echo "FAIL: plot_bonds.py wrote no PNG"; exit 1; }
grep -q "broken bonds, band index" "$work/bonds.txt" || { echo "FAIL: no band index"; exit 1; }
# the figures' helpers: the ensemble mean and SE on a common strain grid, eq. 30 only over the data
"$py" - "$src/analysis" <<'PY'
import math, sys
sys.path.insert(0, sys.argv[1])
import report as r
a = {"ts": {"axial_strain": [0.0, 0.01, 0.02], "q_Pa": [0.0, 1e6, 2e6]}}
b = {"ts": {"axial_strain": [0.0, 0.02, 0.03], "q_Pa": [0.0, 4e6, 6e6]}}
x, m, se = r.ensemble_curve([a, b], "q_Pa")
assert abs(x[-1] - 2.0) < 1e-12, x[-1]                    # to the strain both reached [%]
assert abs(m[-1] - 3.0) < 1e-12 and abs(se[-1] - 1.0) < 1e-12, (m[-1], se[-1])  # (2 + 4)/2, sd sqrt(2) / sqrt(2)
x1, m1, se1 = r.ensemble_curve([a], "q_Pa")
assert se1 is None and m1 == [0.0, 1.0, 2.0]              # one sample: its own curve, no band
xs, ys = r.sr_curve(0.3, 0.5, -0.2, 1.0, 0.25, 0.25, 0.5)
assert abs(xs[0] - 25) < 1e-12 and abs(xs[-1] - 50) < 1e-12  # the bonded data's range, no S_Hb -> 0 spike
assert abs(ys[0] - (0.3 + 0.5 * 1.0 ** -0.2)) < 1e-12
print("figure helpers ok")
PY
grep -q "mean over the samples with a" "$work/report.html" || { echo "FAIL: the series caption does not say what the lines are"; exit 1; }
if "$py" "$src/analysis/report.py" "$src/configs" 2>"$work/err.txt"; then echo "FAIL: accepted a non-campaign folder"; exit 1; fi
grep -q "manifest.json not found" "$work/err.txt" || { echo "FAIL: unclear error"; cat "$work/err.txt"; exit 1; }
# the page renders in a real browser (CI installs chromium; MHBS_NO_BROWSER=1 skips it on purpose)
set +e
"$src/analysis/check_report_render.sh" "$work/report.html" "$work/shot.png"
rc=$?
set -e
if [ $rc -eq 77 ]; then
  [ "${MHBS_NO_BROWSER:-0}" = 1 ] || { echo "FAIL: no chromium to render the report (install chromium, or set MHBS_NO_BROWSER=1)"; exit 1; }
  echo "browser check skipped (MHBS_NO_BROWSER=1)"
elif [ $rc -ne 0 ]; then
  exit 1
fi
echo ok
