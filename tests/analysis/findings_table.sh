#!/usr/bin/env bash
# analysis/reconcile/findings_table.py: the published Table 1 against itself changes no verdict and
# counts the same findings reproduced on both sides (6 of 18 in docs/table1/literal); against a programme
# with one finding moved (a copy of its fits.json with eq. 30's R² made positive and its exponent
# set in [M]'s band) exactly that finding changes; a missing folder is refused.
set -euo pipefail
src="$2"; work="$3"
py=$("$src/scripts/python-with-matplotlib") || { echo "FAIL: no python3 with matplotlib (install python3-matplotlib)"; exit 1; }
rm -rf "$work"; mkdir -p "$work/moved"
t="$src/analysis/reconcile/findings_table.py"
out=$("$py" "$t" "$src/docs/table1/literal" "$src/docs/table1/literal" --csv "$work/same.csv")
head -1 <<< "$out"
grep -q "Reproduced: \([0-9]*\) of 18 against \1 of 18; 0 verdicts changed" <<< "$out" || { echo "FAIL: self-comparison"; exit 1; }
[ "$(wc -l < "$work/same.csv")" -eq 19 ] || { echo "FAIL: CSV rows"; exit 1; }
cp "$src/docs/table1/literal/cases.csv" "$work/moved/"
"$py" - "$src/docs/table1/literal/fits.json" "$work/moved/fits.json" <<'PY'
import json, sys
f = json.load(open(sys.argv[1]))
sr = f["santamarina_ruppel"]
sr["r2"] = 0.9
sr["c"] = 1.15
for p in sr.get("per_sample", []):
    p["c"] = 1.15
    p["r2"] = 0.9
json.dump(f, open(sys.argv[2], "w"))
PY
out=$("$py" "$t" "$src/docs/table1/literal" "$work/moved" --csv "$work/moved.csv")
head -1 <<< "$out"
changed=$(awk -F, 'NR > 1 && $NF == "yes"' "$work/moved.csv" | wc -l)
[ "$changed" -eq 1 ] || { echo "FAIL: expected exactly one changed verdict, got $changed"; exit 1; }
grep -q "saturation exponent.*,yes$" "$work/moved.csv" || { echo "FAIL: the moved finding is not the one that changed"; exit 1; }
if "$py" "$t" "$src/docs/table1/literal" "$work/none" > /dev/null 2>&1; then echo "FAIL: a missing folder accepted"; exit 1; fi
echo ok
