#!/usr/bin/env bash
# analysis/compare_campaigns.py on two hand-made fitted campaigns whose samples pair by seed
# (the variant's samples 1, 2 are the base's 2, 3): paired differences, the sigma_3' trend and
# the envelopes against numbers worked out by hand; an unpaired seed is left out; one-sample
# campaigns pair on the same sample checkpoint only; bad folders fail.
set -euo pipefail
src="$2"; work="$3"
py=python3; command -v "$py" >/dev/null || py=/usr/bin/python3
rm -rf "$work"; mkdir -p "$work/base" "$work/var"
"$py" - "$work" <<'PY'
import json, sys
w = sys.argv[1]
def peak(cond, s3, sample, q, u, A):
    return {"condition": cond, "confining_pressure_eff_Pa": s3, "sample": sample, "peak_q_Pa": q,
            "max_excess_pore_pressure_Pa": u, "residual_q_Pa": 0.5 * q, "skempton_A_at_peak": A}
def env(cond, phis):
    ps = [{"sample": k + 1, "phi_deg": p, "c_Pa": 1e6} for k, p in enumerate(phis)]
    return {"condition": cond, "effective": {"per_sample": ps}}
base = {"peaks": [peak("T268", 1e6, k, q, 8e5, 0.5) for k, q in ((1, 1.0e6), (2, 1.1e6), (3, 1.2e6))]
                 + [peak("T268", 3e6, k, q, 8e5, 0.5) for k, q in ((1, 1.0e6), (2, 1.1e6), (3, 1.2e6))]
                 + [peak("clean", 1e6, 1, 5e5, 4e5, 0.4)],
        "envelopes": [env("T268", [20, 21, 22])]}
# variant samples 1, 2, 3 = seeds 2, 3, 4: peak q +2 %, +4 % at 1 MPa, +12 %, +14 % at 3 MPa; seed 4 has no pair
var = {"peaks": [peak("T268", 1e6, 1, 1.122e6, 8e5, 0.6), peak("T268", 1e6, 2, 1.248e6, 8e5, 0.7),
                 peak("T268", 1e6, 3, 5e6, 1e5, 0.1),
                 peak("T268", 3e6, 1, 1.232e6, 8e5, 0.5), peak("T268", 3e6, 2, 1.368e6, 8e5, 0.5)],
       "envelopes": [env("T268", [24, 26, 90])]}
for name, fits, seeds in (("base", base, [1, 2, 3]), ("var", var, [2, 3, 4])):
    json.dump(fits, open(f"{w}/{name}/fits.json", "w"))
    json.dump({"sample_seeds": seeds}, open(f"{w}/{name}/campaign.json", "w"))
PY
out=$("$py" "$src/analysis/compare_campaigns.py" "$work/base" "$work/var" --markdown "$work/c.md" --csv "$work/c.csv" 2>&1)
echo "$out"
fail() { echo "FAIL: $*"; exit 1; }
# 1 MPa: +2, +4 % -> +3.00 +- 1.00 (sd sqrt 2 / sqrt 2): 3 SE, within t95(2 samples) = 12.71 SE;
# u unchanged; A +0.1, +0.2 -> +0.150 +- 0.050
grep -q '^| T268 | 1 | 2 | 1.150 → 1.185 | +3.00 ± 1.00 | +0.00 ± 0.00 | +3.00 ± 1.00 | +0.150 ± 0.050 | within t95 SE |' <<< "$out" \
  || fail "1 MPa row"
# 3 MPa: +13.00 +- 1.00 = 13 SE > 12.71: differs
grep -q '^| T268 | 3 | 2 | .* | +13.00 ± 1.00 | .* | differs |' <<< "$out" || fail "3 MPa row"
# trend 1 -> 3 MPa: base 0, 0 %; variant 9.804, 9.615 % -> +9.7 +- 0.1
grep -q '^| T268 | 1 → 3 | 2 | +0.0 ± 0.0 | +9.7 ± 0.1 | +9.7 ± 0.1 | differs |' <<< "$out" || fail "sigma_3' trend"
# envelope: base seeds 2, 3 -> 21, 22; variant 24, 26 -> change +3, +4 = +3.5 +- 0.5 (seed 4's 90 unpaired)
grep -q '^| T268 | effective | 2 | 21.5 ± 0.5 | 25.0 ± 1.0 | +3.5 ± 0.5 |' <<< "$out" || fail "envelope row"
grep -q 'clean' <<< "$out" && fail "a base-only condition was compared"
cmp -s <(echo "$out") "$work/c.md" || fail "--markdown differs from the printed tables"
grep -q '^condition,confining_pressure_eff_MPa,samples,base_peak_q_MPa,variant_peak_q_MPa,d_peak_q_pct,d_peak_q_pct_se,' "$work/c.csv" \
  || fail "CSV header"
[ "$(wc -l < "$work/c.csv")" -eq 3 ] || fail "CSV rows"
# one-sample campaigns pair when they ran on the same prepared sample (checkpoint path)
mkdir -p "$work/one_a" "$work/one_b"
echo '{"peaks": [{"condition": "S25", "confining_pressure_eff_Pa": 1e6, "sample": 1, "peak_q_Pa": 1e6}]}' > "$work/one_a/fits.json"
echo '{"peaks": [{"condition": "S25", "confining_pressure_eff_Pa": 1e6, "sample": 1, "peak_q_Pa": 1.1e6}]}' > "$work/one_b/fits.json"
for d in one_a one_b; do echo '{"sample_checkpoint": "runs/sample_small/sample.ckpt"}' > "$work/$d/campaign.json"; done
out=$("$py" "$src/analysis/compare_campaigns.py" "$work/one_a" "$work/one_b" 2>&1) || fail "one-sample pairing: $out"
grep -q '^| S25 | 1 | 1 | 1.000 → 1.100 | +10.00 | ' <<< "$out" || fail "one-sample pairing row: $out"
echo '{"sample_checkpoint": "runs/other/sample.ckpt"}' > "$work/one_b/campaign.json"
if "$py" "$src/analysis/compare_campaigns.py" "$work/one_a" "$work/one_b" 2>/dev/null; then fail "different samples were paired"; fi
# a folder that is not a fitted campaign, and campaigns without a shared case, are errors
if "$py" "$src/analysis/compare_campaigns.py" "$work/base" "$work/nothing" 2>"$work/err"; then fail "missing folder accepted"; fi
grep -q "fits.json not found" "$work/err" || fail "no clear error for a missing fits.json"
mkdir -p "$work/other"; echo '{"peaks": []}' > "$work/other/fits.json"; echo '{"sample_seeds": [1, 2]}' > "$work/other/campaign.json"
if "$py" "$src/analysis/compare_campaigns.py" "$work/base" "$work/other" 2>"$work/err"; then fail "no shared case accepted"; fi
grep -q "share no finished case" "$work/err" || fail "no clear error without shared cases"
# a published base (docs/table1: fits.json with its sample_seeds, no campaign.json) pairs the same
mkdir -p "$work/published"
"$py" -c "import json, sys; f = json.load(open(sys.argv[1])); f['sample_seeds'] = [1, 2, 3]; json.dump(f, open(sys.argv[2], 'w'))" \
  "$work/base/fits.json" "$work/published/fits.json"
out2=$("$py" "$src/analysis/compare_campaigns.py" "$work/published" "$work/var" 2>&1) || fail "published base: $out2"
cmp -s <(echo "$out2" | tail -n +2) <(tail -n +2 "$work/c.md") || fail "published base pairs differently (the tables below the header line)"
rm "$work/published/fits.json"; echo '{"peaks": []}' > "$work/published/fits.json"
if "$py" "$src/analysis/compare_campaigns.py" "$work/published" "$work/var" 2>"$work/err"; then fail "unpairable base accepted"; fi
grep -q "has no sample_seeds" "$work/err" || fail "no clear error for a base without seeds"
# a variant that ran fewer sigma_3' than its base: both envelopes refitted on the shared ones
# (base 1/2/3 MPa, variant 1/3 MPa; on 1 and 3 MPa the base's slope is 0.25, the variant's 0.5)
mkdir -p "$work/b3" "$work/v3"
"$py" - "$work" <<'PY'
import json, sys
w = sys.argv[1]
def pk(s3, sample, p, q):
    return {"condition": "T268", "confining_pressure_eff_Pa": s3, "sample": sample, "peak_q_Pa": q,
            "p_eff_at_peak_Pa": p, "max_excess_pore_pressure_Pa": 1e5, "residual_q_Pa": q, "skempton_A_at_peak": 0.5}
b = [pk(s3, k, p, q) for k in (1, 2) for s3, p, q in ((1e6, 1e6, 1.0e6), (2e6, 2e6, 0.9e6), (3e6, 3e6, 1.5e6))]
v = [pk(s3, k, p, q) for k in (1, 2) for s3, p, q in ((1e6, 1e6, 1.1e6), (3e6, 3e6, 2.1e6))]
env = {"condition": "T268", "effective": {"per_sample": [{"sample": k, "phi_deg": 99, "c_Pa": 9e9} for k in (1, 2)]}}
for name, peaks in (("b3", b), ("v3", v)):
    json.dump({"peaks": peaks, "envelopes": [env]}, open(f"{w}/{name}/fits.json", "w"))
    json.dump({"sample_seeds": [1, 2]}, open(f"{w}/{name}/campaign.json", "w"))
PY
out3=$("$py" "$src/analysis/compare_campaigns.py" "$work/b3" "$work/v3" 2>&1) || fail "fewer sigma_3': $out3"
# phi asin(0.25) = 14.48 -> 30.00 deg; c = a / cos(phi): 0.75 / 0.9682 = 0.77, 0.6 / 0.8660 = 0.69 MPa
grep -q "^| T268 (both on σ3' = 1, 3 MPa) | effective | 2 | 14.5 ± 0.0 | 30.0 ± 0.0 | +15.5 ± 0.0 | 0.77 ± 0.00 | 0.69 ± 0.00 | -0.08 ± 0.00 |" <<< "$out3" \
  || fail "envelopes on the shared sigma_3': $out3"
echo "ok"
