#!/usr/bin/env bash
# report.py and plot_bonds.py on the smoke campaign (fixture of the campaign test): figures and a self-contained
# report.html with our fits beside the manuscript's and every finding given a verdict; it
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
for k in ("Conditions and results", "[M] φ", "0.18", "1.15", "reproduced"):
    assert k in h, f"missing {k!r}"
verdicts = re.findall(r'<span class="(reproduced|not-reproduced|insufficient-data)">', h)
assert len(verdicts) >= 15, len(verdicts)
for f in ("series_saturation.png", "peak_vs_SHb.png", "phi_c_vs_SHb.png"):
    assert os.path.getsize(os.path.join(sys.argv[2], "figures", f)) > 10000, f
print("report ok:", len(imgs), "figures,", len(verdicts), "findings")
PY
# plot_bonds.py on a bonded case of the same campaign ([M] Fig. 11)
"$py" "$src/analysis/plot_bonds.py" "$campaign/cases/S50_1MPa" --strains 0.01 0.05 -o "$work/bonds.png" | tee "$work/bonds.txt"
test -s "$work/bonds.png" || { echo "FAIL: plot_bonds.py wrote no PNG"; exit 1; }
grep -q "broken bonds, band index" "$work/bonds.txt" || { echo "FAIL: no band index"; exit 1; }
if "$py" "$src/analysis/report.py" "$src/configs" 2>"$work/err.txt"; then echo "FAIL: accepted a non-campaign folder"; exit 1; fi
grep -q "manifest.json not found" "$work/err.txt" || { echo "FAIL: unclear error"; cat "$work/err.txt"; exit 1; }
set +e
"$src/analysis/check_report_render.sh" "$work/report.html" "$work/shot.png"
rc=$?
set -e
[ $rc -eq 0 ] || [ $rc -eq 77 ] || exit 1
echo ok
