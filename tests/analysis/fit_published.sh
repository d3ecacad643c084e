#!/usr/bin/env bash
# `mhbs fit` on the published Table 1 folder (docs/table1/literal: fits.json, no manifest): refitted
# with its own settings it reproduces every published fit and the case tables exactly; with
# --sr-normaliser porosity the Santamarina-Ruppel fit uses n = e/(1+e) (each sample's R^2
# recomputed here from its a, b, c and the peaks); without --output, and on a folder with
# neither manifest nor fits, it refuses.
set -euo pipefail
mhbs="$1"; src="$2"; work="$3"
py=python3; command -v "$py" >/dev/null || py=/usr/bin/python3
rm -rf "$work"; mkdir -p "$work/empty"
fail() { echo "FAIL: $*" >&2; exit 1; }
pub="$src/docs/table1/literal"
if "$mhbs" fit "$pub" > "$work/no_out.txt" 2>&1; then fail "a published folder refitted in place"; fi
grep -q "refit it into another folder with --output" "$work/no_out.txt" || fail "no --output message: $(cat "$work/no_out.txt")"
if "$mhbs" fit "$work/empty" > "$work/empty.txt" 2>&1; then fail "an empty folder was fitted"; fi
grep -q "neither manifest.json" "$work/empty.txt" || fail "no message for an empty folder: $(cat "$work/empty.txt")"
if "$mhbs" fit "$pub" -o "$work/x" --sr-normaliser volume > /dev/null 2>&1; then fail "a bad normaliser was accepted"; fi
"$mhbs" fit "$pub" -o "$work/same" > /dev/null
"$mhbs" fit "$pub" -o "$work/porosity" --sr-normaliser porosity > /dev/null
for f in fits.csv cases.csv; do cmp "$pub/$f" "$work/same/$f" || fail "$f differs from the published one"; done
"$py" - "$pub" "$work" <<'PY'
import json, sys
pub, w = sys.argv[1], sys.argv[2]
P = json.load(open(pub + "/fits.json")); S = json.load(open(w + "/same/fits.json"))
Q = json.load(open(w + "/porosity/fits.json"))
# every published number, but the standard error of the stability margin (5 equal values
# whose last bits differed in the runs), comes back exactly
def flat(x, p=""):
    if isinstance(x, dict):
        for k, v in x.items(): yield from flat(v, p + "/" + k)
    elif isinstance(x, list):
        for i, v in enumerate(x): yield from flat(v, p + "/" + str(i))
    else: yield p, x
a, b = dict(flat(P)), dict(flat(S))
bad = [k for k in a if a[k] != b.get(k) and not k.endswith("hydrate_stability_margin_Pa_se")]
assert not bad, bad[:5]
import os
assert S["fit_settings"]["sr_normaliser"] == "void_ratio" and S["refitted_from"] == os.path.basename(os.path.normpath(pub))  # the name, not a machine path
sr = Q["santamarina_ruppel"]
assert sr["normaliser_n"] == "porosity" and Q["fit_settings"]["sr_normaliser"] == "porosity"
assert Q["envelopes"] == P["envelopes"], "the normaliser moved an envelope"
qc = sr["q_maxc_Pa"] * 1e-6
series = {e["condition"] for e in P["envelopes"] if sr["series"] in e["series"]}
def r2(fit, n_of):
    pts = [p for p in P["peaks"] if p["condition"] in series and p["sample"] == fit["sample"]]
    y = [p["peak_q_Pa"] * 1e-6 for p in pts]
    f = [fit["a"] * p["confining_pressure_eff_Pa"] * 1e-6 +
         (fit["b"] * qc * (p["S_Hb"] / n_of(p["void_ratio_consolidated"])) ** fit["c"] if p["S_Hb"] > 0 else 0.0)
         for p in pts]
    m = sum(y) / len(y)
    return 1 - sum((u - v) ** 2 for u, v in zip(y, f)) / sum((u - m) ** 2 for u in y)
for fit in sr["per_sample"]:
    por, vr = r2(fit, lambda e: e / (1 + e)), r2(fit, lambda e: e)
    assert abs(por - fit["r2"]) < 1e-9, (fit, por)
    assert abs(vr - fit["r2"]) > 1e-6, "the porosity fit looks like the void-ratio one"
assert abs(sr["c"] - P["santamarina_ruppel"]["c"]) > 0, "the exponent did not move"
print("published refit ok; porosity: c = %.4g (void ratio %.4g)" % (sr["c"], P["santamarina_ruppel"]["c"]))
PY
