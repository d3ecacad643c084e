#!/usr/bin/env bash
# analysis/report.py --splice-variants: switch variants put into an existing report.html against a
# published base (fits.json with sample_seeds, no campaign.json); each replaces the block of its
# folder name, the others stay; an old report without markers, a missing file and no --variant fail.
set -euo pipefail
src="$2"; work="$3"
py=python3; command -v "$py" >/dev/null || py=/usr/bin/python3
rm -rf "$work"; mkdir -p "$work/base" "$work/var_a" "$work/var_b"
"$py" - "$work" <<'PY'
import json, sys
w = sys.argv[1]
def peak(s3, sample, q):
    return {"condition": "T268", "confining_pressure_eff_Pa": s3, "sample": sample, "peak_q_Pa": q,
            "max_excess_pore_pressure_Pa": 8e5, "residual_q_Pa": 0.5 * q, "skempton_A_at_peak": 0.5}
json.dump({"sample_seeds": [1, 2], "peaks": [peak(1e6, 1, 1.0e6), peak(1e6, 2, 1.1e6)]}, open(f"{w}/base/fits.json", "w"))
# var_a: +2 %, +4 % -> +3.00 +- 1.00; var_b: +10 %, +10 % -> +10.00 +- 0.00
for name, qs in (("var_a", (1.02e6, 1.144e6)), ("var_b", (1.1e6, 1.21e6))):
    json.dump({"peaks": [peak(1e6, 1, qs[0]), peak(1e6, 2, qs[1])]}, open(f"{w}/{name}/fits.json", "w"))
    json.dump({"sample_seeds": [1, 2], "campaign": f"configs/{name}.toml"}, open(f"{w}/{name}/campaign.json", "w"))
PY
fail() { echo "FAIL: $*"; exit 1; }
rep="$work/report.html"
printf '<!DOCTYPE html>\n<html><body>\n<h2>Findings</h2><p>kept</p>\n<h2>Figures</h2><img>\n</body></html>\n' > "$rep"
splice() { "$py" "$src/analysis/report.py" "$work/base" --splice-variants "$rep" "$@"; }
splice --variant "$work/var_a" >/dev/null || fail "first splice"
grep -q '<td>+3.00 ± 1.00</td>' "$rep" || fail "var_a's paired difference not in the report"
grep -q '<h3>var_a (configs/var_a.toml)</h3>' "$rep" || fail "var_a's heading"
# the section sits before the figures, the rest of the report is kept
"$py" - "$rep" <<'PY' || fail "section placement"
import sys
d = open(sys.argv[1], encoding="utf-8").read()
assert d.index("<!-- variants:begin -->") < d.index("var_a") < d.index("<!-- variants:end -->") < d.index("<h2>Figures</h2>")
assert "<p>kept</p>" in d and "<img>" in d
PY
splice --variant "$work/var_a" --variant "$work/var_b" >/dev/null || fail "second splice"
[ "$(grep -c 'variant:var_a:begin' "$rep")" -eq 1 ] || fail "var_a spliced twice"
[ "$(grep -c 'Switch variants beside the programme' "$rep")" -eq 1 ] || fail "two variant sections"
grep -q '<td>+10.00 ± 0.00</td>' "$rep" || fail "var_b's paired difference"
# var_b alone later: var_a's block stays
splice --variant "$work/var_b" >/dev/null || fail "third splice"
grep -q '<td>+3.00 ± 1.00</td>' "$rep" || fail "var_a's block lost when var_b was spliced alone"
[ "$(grep -c 'variant:var_b:begin' "$rep")" -eq 1 ] || fail "var_b spliced twice"
# errors: an older report (a variants section without markers), a missing file, no --variant
printf '<html><body><h2>Switch variants beside the programme</h2>\n<h2>Figures</h2></body></html>\n' > "$work/old.html"
if "$py" "$src/analysis/report.py" "$work/base" --splice-variants "$work/old.html" --variant "$work/var_a" 2>"$work/err"; then fail "old report accepted"; fi
grep -q "markers" "$work/err" || fail "no clear error for an old report: $(cat "$work/err")"
if splice --variant "$work/var_a" --splice-variants "$work/none.html" 2>"$work/err"; then fail "missing report accepted"; fi
grep -q "none.html not found" "$work/err" || fail "no clear error for a missing report"
if splice 2>"$work/err"; then fail "no --variant accepted"; fi
grep -q "needs at least one --variant" "$work/err" || fail "no clear error without --variant"
echo ok
