#!/usr/bin/env python3
"""The verdict logic of analysis/findings.py on synthetic case tables: each verdict kind is
reachable, the t-quantile threshold and the bands are respected, a finding stated for one
condition is judged on it, a pooled trend that one part contradicts is mixed, a fit worse than
the mean describes nothing, paired differences resolve an effect that the sample-to-sample
scatter would hide, one sample decides nothing.
usage: findings_test.py <source dir>"""
import math
import random
import sys

sys.path.insert(0, sys.argv[1] + "/analysis")
import findings as fd  # noqa: E402

R, C, U, N = fd.REPRODUCED, fd.CONTRADICTED, fd.UNRESOLVED, fd.NODATA

# the decision rules themselves, at and around their thresholds: the two-sided 95 % t-quantile
# for n samples (n - 1 degrees of freedom), not a flat 2
assert fd.t95(5) == 2.776 and fd.t95(3) == 4.303 and fd.t95(2) == 12.706 and math.isnan(fd.t95(1))
assert fd.t95(24) == fd.t95(23) == 2.074  # between tabulated dof: the smaller dof's, larger quantile
assert fd.direction(2.776, 1.0, +1, 5) == R          # exactly t95(5) SE
assert fd.direction(2.775, 1.0, +1, 5) == U
assert fd.direction(2.776, 1.0, +1, 3) == U          # at n = 3 it takes 4.30 SE
assert fd.direction(4.303, 1.0, +1, 3) == R
assert fd.direction(1.0, 0.5, +1, 5) == U            # 2 SE no longer decides
assert fd.direction(-3.0, 1.0, +1, 5) == C
assert fd.direction(-3.0, 1.0, -1, 5) == R
assert fd.direction(1.0, math.nan, +1, 1) == U       # one sample
assert fd.direction(1.0, 0.0, +1, 5) == U            # a zero standard error decides nothing
assert "zero standard error" in fd.note_se(1.0, 0.0, 5) and "one sample" in fd.note_se(1.0, math.nan, 1)
assert fd.band(0.25, 0.5 / 2.776, -1.0, 0.75, 5) == R  # 0.25 + t95 x SE = 0.75, the band's edge
assert fd.band(0.25, 0.5 / 2.775, -1.0, 0.75, 5) == U
assert fd.band(0.30, 0.15 / 2.776 - 1e-9, -0.15, 0.15, 5) == C    # 0.30 - t95 SE > 0.15
assert fd.band(0.30, 0.15 / 2.776 + 1e-9, -0.15, 0.15, 5) == U
assert fd.combine(R, R) == R and fd.combine(R, U) == U and fd.combine(R, C) == C and fd.combine(R, fd.MIXED) == fd.MIXED
# a pooled trend: reproduced only when no part contradicts it at 2 SE
parts = {"1 MPa": {1: 0.20, 2: 0.21, 3: 0.19}, "3 MPa": {1: -0.10, 2: -0.11, 3: -0.09}}
assert fd.pooled(R, parts, sign=+1)[0] == fd.MIXED and "1 of 2" in fd.pooled(R, parts, sign=+1)[1]
assert fd.pooled(R, {"1 MPa": parts["1 MPa"]}, sign=+1) == (R, "")
m, se, n = fd.mean_se([1.0, 2.0, 3.0])
assert n == 3 and m == 2.0 and abs(se - 1 / math.sqrt(3)) < 1e-12
assert math.isnan(fd.mean_se([4.0])[1]) and fd.mean_se({1: 2.0, 2: 4.0})[0] == 3.0

# a synthetic programme: conditions x sigma_3' x samples. Each sample carries a common offset of
# -20 .. +20 % (a stronger or weaker sample), far larger than the effects; pairing removes it.
rng = random.Random(7)
SAMPLES = [1, 2, 3, 4, 5]
offset = dict(zip(SAMPLES, (0.80, 0.90, 1.00, 1.10, 1.20)))
noise = 0.003  # per case, relative


def cases_for(conditions, samples):
    cases = []
    for name, (T, P, S, series, q_factor, u_factor, A) in conditions.items():
        for s3 in (1e6, 2e6, 3e6):
            for smp in samples:
                q = 1e6 * (1 + 0.3 * s3 / 1e6) * q_factor * offset[smp] * (1 + rng.gauss(0, noise))
                u = 0.9 * s3 * u_factor * offset[smp] * (1 + rng.gauss(0, noise))
                res = 0.7e6 * (1 + 0.3 * s3 / 1e6) * offset[smp] * (1.02 if S > 0 else 1.0) * (1 + rng.gauss(0, noise))  # bonded: +2 %
                summ = {"peak_q_Pa": q, "residual_q_Pa": res, "axial_strain_at_peak": 0.010 * (1 + rng.gauss(0, 0.02)),
                        "axial_strain_at_max_excess_pore_pressure": 0.009 * (1 + rng.gauss(0, 0.02)), "max_excess_pore_pressure_Pa": u,
                        "skempton_A_at_peak": A * (1 + rng.gauss(0, noise))}
                ts = {"u_excess_mean_Pa": [0.0, u, (0.6 + rng.gauss(0, 0.01)) * u]}
                cases.append({"name": f"{name}_{s3 / 1e6:g}MPa_s{smp}", "condition": name, "sample": smp,
                              "s3_Pa": s3, "T_K": T, "P_Pa": P, "S_Hb": S, "series": series,
                              "summary": summ, "ts": ts})
    return cases


conds = {
    # saturation: +10 % peak q per step, A falls, u +8 %
    "clean": (283.0, 10e6, 0.0, ["saturation"], 1.00, 1.00, 0.9),
    "S25": (283.0, 10e6, 0.25, ["saturation", "temperature"], 1.10, 1.04, 0.8),
    "S50": (283.0, 10e6, 0.50, ["saturation"], 1.20, 1.08, 0.7),
    # temperature: the warm sample is 3 % *stronger* (against [M]); u within 1 %
    "T268": (268.0, 10e6, 0.25, ["temperature"], 1.07, 1.01, 0.8),
    # back pressure: no effect on q beyond the noise; u 30 % higher at 20 MPa (outside the band)
    "P5": (274.0, 5e6, 0.30, ["back_pressure"], 1.10, 1.00, 0.8),
    "P20": (274.0, 20e6, 0.30, ["back_pressure"], 1.10, 1.30, 0.8),
}
# with S25 in the temperature series at 283 K, T268 is the cold end: q(283) / q(268) = 1.10 / 1.07 (+2.8 %)
fits = {
    "envelopes": [
        {"condition": "clean", "effective": {"per_sample": [{"sample": s, "phi_deg": 21 + 0.1 * s, "c_Pa": 0} for s in SAMPLES]},
         "total": {"per_sample": [{"sample": s, "phi_deg": 17 + 0.1 * s, "c_Pa": 0.1e6} for s in SAMPLES]}},
        {"condition": "S25", "effective": {"per_sample": [{"sample": s, "phi_deg": 17 + 0.12 * s, "c_Pa": 0.5e6} for s in SAMPLES]},
         "total": {"per_sample": [{"sample": s, "phi_deg": 8 + 0.1 * s, "c_Pa": 0.8e6 + 0.01e6 * s} for s in SAMPLES]}},
        {"condition": "S50", "effective": {"per_sample": [{"sample": s, "phi_deg": 17 + 0.5 * (-1) ** s, "c_Pa": 1e6} for s in SAMPLES]},
         "total": {"per_sample": [{"sample": s, "phi_deg": 8, "c_Pa": 1.5e6 + 0.01e6 * s} for s in SAMPLES]}},
    ],
    "santamarina_ruppel": {"c": 1.10, "se_c": 0.05, "uncertainty": "standard error over the samples' fits",
                           "per_sample": [{"sample": s, "c": 1.08 + 0.01 * s, "r2": 0.9} for s in SAMPLES]},
}
found = {t: (v, ev) for t, v, ev in fd.findings(cases_for(conds, SAMPLES), fits)}


def verdict(prefix):
    hits = [k for k in found if k.startswith(prefix)]
    assert len(hits) == 1, (prefix, hits)
    return found[hits[0]]


for prefix, want in [
        ("§6.3 peak strength enhanced by S_Hb", R),               # +20 % paired, hidden by +-15 % offsets unpaired
        ("§6.3 maximum excess pore pressure enhanced", R),
        ("§6.2 lower temperature → higher peak strength", C),    # the warm case is stronger
        ("§6.2 temperature has a small impact", R),              # u differs by ~3 % < 15 %
        ("§6.2 higher back pressure → higher peak strength", U),  # no effect: within 2 SE
        ("§6.2 pore-pressure histories of similar magnitude", C),  # +30 % > 15 %
        ("§6.1 peak q increases with σ3'", R),
        ("§6.1 maximum excess pore pressure increases with σ3'", R),
        ("§6.1 the bonded samples' residual q is close", R),     # +2 %, inside +-15 %
        ("§6.1 strain softening", R),
        ("§6.1 excess pore pressure rises to its maximum", R),
        ("§6.3 φ' and φ fall from S_Hb = 0 to 25 %", R),
        ("§6.3 φ' rises again from S_Hb = 25 to 50 %", U),        # +-0.5 deg alternating around no change
        ("§6.3 total cohesion rises with S_Hb", R),
        ("§6.3 the saturation exponent of eq. 30 is near 1.15", R),
        ("lab: Skempton's A at failure falls", R),
        ("§6.2 total φ and c increase with back pressure", N),   # no envelopes for P5 / P20
]:
    v, ev = verdict(prefix)
    assert v == want, (prefix, v, ev, want)
assert "±" in verdict("§6.3 peak strength enhanced by S_Hb")[1]
# the paired difference resolves what independent means cannot: S25 is 10 % stronger than clean
# on every sample, but the samples differ by -20 .. +20 %
table = cases_for(conds, SAMPLES)
ens = fd.Ensemble(table)
pq = fd.mean_se(ens.paired_rel("clean", "S25", "peak_q_Pa"))
assert fd.direction(pq[0], pq[1], +1, pq[2]) == R and abs(pq[0] - 0.10) < 0.01, pq
q = lambda cond: [c["summary"]["peak_q_Pa"] for c in table if c["condition"] == cond and c["s3_Pa"] == 1e6]
(mc, sc, _), (m2, s2, _) = fd.mean_se(q("clean")), fd.mean_se(q("S25"))
assert fd.direction(m2 / mc - 1, math.hypot(sc, s2) / mc, +1, 5) == U, "the unpaired comparison should not resolve it"

# A finding [M] states for one condition is judged on it: T268's peak q falls with sigma_3'
# (here: -12 % from 1 to 3 MPa) while every other condition rises, so the sigma_3' trend of
# [M] Fig. 10 is contradicted, though pooled over the conditions it would rise.
def falling_T268(cases):
    for c in cases:
        if c["condition"] == "T268":  # q(s3) = q(1 MPa) (1 - 0.06 (s3 - 1 MPa)) instead of rising by 0.3 / MPa
            s3 = c["s3_Pa"] / 1e6
            c["summary"]["peak_q_Pa"] *= (1.0 - 0.06 * (s3 - 1.0)) * 1.3 / (1 + 0.3 * s3)
    return cases


f2 = {t: (v, ev) for t, v, ev in fd.findings(falling_T268(cases_for(conds, SAMPLES)), fits)}
hit = [k for k in f2 if k.startswith("§6.1 peak q increases with σ3'")]
assert len(hit) == 1 and "T268" in hit[0] and f2[hit[0]][0] == C, f2[hit[0]]


# A pooled trend contradicted by one of its parts is mixed: S50 is 20 % stronger than clean at
# 1 and 2 MPa but 15 % weaker at 3 MPa; the mean over sigma_3' still rises (+8 %).
def weak_S50_at_3MPa(cases):
    for c in cases:
        if c["condition"] == "S50" and c["s3_Pa"] == 3e6:
            c["summary"]["peak_q_Pa"] *= 0.85 / 1.20
    return cases


f3 = {t: (v, ev) for t, v, ev in fd.findings(weak_S50_at_3MPa(cases_for(conds, SAMPLES)), fits)}
v, ev = [f3[k] for k in f3 if k.startswith("§6.3 peak strength enhanced by S_Hb")][0]
assert v == fd.MIXED and "3 MPa" in ev, (v, ev)

# eq. 30 worse than the data's mean (R² < 0) describes nothing; one sample's fit decides nothing
bad_sr = {"per_sample": [{"sample": s, "c": 1.1 + 0.01 * s, "r2": -0.3} for s in SAMPLES]}
assert fd.sr_verdict(bad_sr, "c", 0.9, 1.4)[0] == fd.UNDESCRIBED
good_sr = {"per_sample": [{"sample": s, "c": 1.1 + 0.01 * s, "r2": 0.9} for s in SAMPLES]}
assert fd.sr_verdict(good_sr, "c", 0.9, 1.4)[0] == R
one_sr = {"per_sample": [{"sample": 1, "c": 1.12, "r2": 0.9}], "c": 1.12, "se_c": 0.01}
assert fd.sr_verdict(one_sr, "c", 0.9, 1.4)[0] == U
# a missing case is named in the evidence
short = [c for c in cases_for(conds, SAMPLES) if not (c["condition"] == "S50" and c["sample"] == 2 and c["s3_Pa"] == 1e6)]
ev = [e for t, v, e in fd.findings(short, fits) if t.startswith("§6.3 peak strength enhanced by S_Hb")][0]
assert "missing: S50 1 MPa s2" in ev, ev

# one sample decides no paired comparison; missing conditions give "insufficient data"
one = {t: v for t, v, ev in fd.findings(cases_for(conds, [1]), {"envelopes": [], "santamarina_ruppel": {}})}
for t, v in one.items():
    assert v in (U, N), (t, v)
only = {k: conds[k] for k in ("S25", "S50")}
few = {t: v for t, v, ev in fd.findings(cases_for(only, SAMPLES), {"envelopes": []})}
assert few[[k for k in few if k.startswith("§6.2 lower temperature")][0]] == N
assert few[[k for k in few if k.startswith("§6.1 the bonded samples")][0]] == N
# a finding without its data keeps the text it has with data: the table of two campaigns
# (reconcile/findings_table.py) pairs them by it
no_S50 = {t: v for t, v, ev in fd.findings(cases_for({k: c for k, c in conds.items() if k != "S50"}, SAMPLES), fits)}
for t, v in list(one.items()) + list(no_S50.items()):
    if v == N:
        assert t in found, f"text differs without data: {t}"
assert no_S50[[k for k in no_S50 if k.startswith("§6.3 φ' rises again")][0]] == N
# every finding names what would move it (the report shows it where we disagree), and each
# LEVERS entry is used by a finding
for t in found:
    assert fd.levers(t), f"no lever for: {t}"
for key, _ in fd.LEVERS:
    assert any(key in t for t in found), key
print("findings verdicts ok:", len(found), "findings")
