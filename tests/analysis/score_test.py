#!/usr/bin/env python3
"""analysis/reconcile/score.py's design arithmetic, on the registered design.csv and on planted
responses: the design is the 2^(6-2) of resolution IV that design.md describes (E = ABC, F = BCD,
its alias chains), an effect computed over the 16 runs returns the planted one (and None with a
run missing), the per-sample effects give mean ± SE, an effect is resolved beyond t95(n) SE and
not at it, z is capped and signed by the band's side, a target that cannot be formed enters each
sample's misfit at the cap, and the best run is the one with most targets met, then the lower
misfit.
usage: score_test.py <source dir>"""
import itertools
import math
import os
import random
import sys

src = sys.argv[1]
sys.path.insert(0, os.path.join(src, "analysis", "reconcile"))
sys.path.insert(0, os.path.join(src, "analysis"))
import findings as fd  # noqa: E402
import score  # noqa: E402

levels, cols = score.design_levels(os.path.join(src, "docs", "studies", "reconcile", "design.csv"))
assert len(levels) == 16 and [c[0] for c in cols] == list("ABCDEF"), (len(levels), cols)
# A-D a full 2^4, E = ABC, F = BCD (design.md)
assert len({tuple(lv[f] for f in "ABCD") for lv in levels.values()}) == 16
for r, lv in levels.items():
    assert lv["E"] == lv["A"] * lv["B"] * lv["C"], r
    assert lv["F"] == lv["B"] * lv["C"] * lv["D"], r


def column(word):
    return [math.prod(levels[r][f] for f in word) for r in sorted(levels)]


def dot(u, v):
    return sum(a * b for a, b in zip(u, v))


# resolution IV: no main effect aliased with another or with a two-factor interaction
for a in "ABCDEF":
    for b in "ABCDEF":
        if a != b:
            assert dot(column(a), column(b)) == 0, (a, b)
    for u, v in itertools.combinations("ABCDEF", 2):
        if a not in (u, v):
            assert dot(column(a), column(u + v)) == 0, (a, u + v)
chains = dict(score.words())
assert len(chains) == 15
assert chains["AB"] == "AB = CE" and chains["AD"] == "AD = EF" and chains["BC"] == "AE = BC = DF", chains
assert chains["ABC"] == "E" and chains["BCD"] == "F" and chains["A"] == "A", chains
assert "3-factor interactions only" in chains["ABD"] and "3-factor interactions only" in chains["ACD"], chains
# the table and the figure list A-F first (E and F are the words ABC and BCD), then the chains
order = [c for _, c in sorted(chains.items(), key=lambda wc: score.chain_order(wc[1]))]
assert order[:6] == list("ABCDEF") and all(not score.is_main(c) for c in order[6:]), order
assert "3-factor" in order[-1] and "3-factor" in order[-2]
for w, chain in chains.items():  # every word of a chain is the same column
    for alias in chain.split(" (")[0].split(" = "):
        assert column(alias) == column(w), (w, alias)

# a planted response: y = 10 + 1.5 A - 0.7 F + 0.4 A D (high - low: twice the coefficients)
y = {r: 10 + 1.5 * lv["A"] - 0.7 * lv["F"] + 0.4 * lv["A"] * lv["D"] for r, lv in levels.items()}
planted = {"A": 3.0, "BCD": -1.4, "AD": 0.8}
for w in chains:
    e = score.effect(levels, y, w)
    assert abs(e - planted.get(w, 0.0)) < 1e-12, (w, e)
assert score.effect(levels, {r: v for r, v in y.items() if r != "run07"}, "A") is None

# sample by sample: three samples, each with its own A effect; mean ± SE is theirs
rng = random.Random(3)
true_a = {1: 2.0, 2: 2.6, 3: 3.1}
per_run = {r: {s: 5 + 0.5 * true_a[s] * lv["A"] + rng.gauss(0, 1e-9) for s in true_a} for r, lv in levels.items()}
m, se, n = score.effects(levels, per_run, "A")
em, ese, en = fd.mean_se(list(true_a.values()))
assert n == 3 and abs(m - em) < 1e-7 and abs(se - ese) < 1e-7, (m, se, em, ese)
assert score.resolved(m, se, n)  # 2.57 against 4.30 x 0.32
mb, seb, nb = score.effects(levels, per_run, "B")
assert abs(mb) < 1e-7 and not score.resolved(mb, seb, nb)
t = fd.t95(3)
assert score.resolved(1.0, 1.0 / t * 0.999, 3) and not score.resolved(1.0, 1.0 / t * 1.001, 3)
assert not score.resolved(1.0, 0.0, 3) and not score.resolved(1.0, math.nan, 1)

# z: (m - value) over the band's half on m's side, capped
tgt = {"value": 10.0, "lo": 8.0, "hi": 11.0}
assert score.zval(tgt, 11.0, 5.0) == 1.0 and score.zval(tgt, 8.0, 5.0) == -1.0
assert score.zval(tgt, 9.0, 5.0) == -0.5 and score.zval(tgt, 100.0, 5.0) == 5.0 and score.zval(tgt, -100.0, 5.0) == -5.0


def row(verdict, z, zs=None):
    return {"id": "t", "verdict": verdict, "z": z, "z_samples": zs or {}}


# a target that cannot be formed (no per-sample z) enters every sample at the cap
rows = [row("met", 1.0, {1: 1.0, 2: 3.0}), row("missed", 5.0), row("met", None)]
ms = score.misfit_per_sample(rows, 5.0)
assert set(ms) == {1, 2}
assert abs(ms[1] - math.sqrt((1 + 25) / 2)) < 1e-12 and abs(ms[2] - math.sqrt((9 + 25) / 2)) < 1e-12, ms
met, scored, mis = score.summary(rows)
assert (met, scored) == (2, 3) and abs(mis - math.sqrt(13)) < 1e-12

# the registered rule: most targets met, then the lower misfit
runs = {"run01": [row("met", 2.0), row("missed", 2.0)],      # 1 met, misfit 2
        "run02": [row("met", 3.0), row("met", 3.0)],         # 2 met, misfit 3
        "run03": [row("met", 1.0), row("met", 1.0)],         # 2 met, misfit 1
        "run04": [row("missed", 0.1), row("missed", 0.1)]}   # 0 met, misfit 0.1
assert score.ranked(runs) == ["run03", "run02", "run01", "run04"], score.ranked(runs)
# a run scored again reproduces its published rows only if every verdict, mean, SE and z is the same
pub = [{"id": "a", "verdict": "met", "mean": 1.0, "se": 0.1, "z": 0.5}, {"id": "F", "verdict": "missed", "mean": math.nan,
                                                                       "se": math.nan, "z": None}]
now = [dict(r) for r in pub]
assert score.same_score(pub, now) == []
now[0]["mean"] = 1.0 + 1e-9
assert score.same_score(pub, now) == ["a"]
now[0]["mean"], now[1]["verdict"] = 1.0, "met"
assert score.same_score(pub, now) == ["F"]
assert score.same_score(pub, now[:1] + [dict(pub[1]), {"id": "new", "verdict": "met", "mean": 0, "se": 0, "z": 0}]) == ["new"]
print("score: the registered design (2^(6-2), resolution IV, its chains), planted effects recovered, "
      "t95 resolution, z, misfit with the cap, and the best-run rule")

# failed cases (scorecard.toml): a target whose cases all failed cannot be formed and enters at the
# cap, missed; a condition the campaign never ran is not a target; a run with a failed case has ended
def rec(cond, s3, k, summ):
    return {"name": f"{cond}_{s3 / 1e6:g}MPa_s{k}", "condition": cond, "sample": k, "s3_Pa": s3, "T_K": 268.0,
            "P_Pa": 1e7, "S_Hb": 0.25, "series": ["temperature"], "summary": summ, "ts": None}


camp = score.Campaign.__new__(score.Campaign)
camp.fits = {}
camp.cases = ([rec("T268", 1e6, k, {"axial_strain_at_peak": 0.004 + 1e-4 * k, "peak_q_Pa": 1e6}) for k in (1, 2, 3)]
              + [rec("T268", 3e6, k, None) for k in (1, 2, 3)])
camp.ens = fd.Ensemble(camp.cases)
eps_targets = [{"id": f"eps_peak_T268_{k}", "what": "", "kind": "band", "measure": "case", "condition": "T268",
                "sigma3_MPa": k, "quantity": "axial_strain_at_peak", "scale": 100.0, "value": 1.25, "lo": 0.5,
                "hi": 2.0} for k in (1, 3)]
eps_targets.append(dict(eps_targets[0], id="eps_peak_S50_1", condition="S50"))
got = {r["id"]: r for r in score.score(camp, eps_targets, {"cap_z": 5.0})}
assert set(got) == {"eps_peak_T268_1", "eps_peak_T268_3"}, got  # S50 never ran: not a target
assert got["eps_peak_T268_3"]["verdict"] == score.MISSED and got["eps_peak_T268_3"]["z"] == 5.0, got
assert "T268_3MPa_s1" in got["eps_peak_T268_3"]["evidence"], got
assert got["eps_peak_T268_1"]["n"] == 3 and got["eps_peak_T268_1"]["z"] < 0
import tempfile  # noqa: E402
with tempfile.TemporaryDirectory() as d:
    with open(os.path.join(d, "manifest.json"), "w") as f:
        json_text = '{"cases": [{"state": "done"}, {"state": "failed"}, {"state": "interrupted"}]}'
        f.write(json_text)
    assert score.run_progress(d) == (2, 3)

# score() on a whole published campaign (docs/table1/literal), against the numbers read here directly
import csv  # noqa: E402
import json  # noqa: E402

if score.tomllib is not None:
    targets, rules = score.load_scorecard()
    table1 = os.path.join(src, "docs", "table1", "literal")
    rows = {r["id"]: r for r in score.score(score.Campaign(table1), targets, rules)}
    with open(os.path.join(table1, "cases.csv")) as f:
        cases = list(csv.DictReader(f))
    with open(os.path.join(table1, "fits.json")) as f:
        fits = json.load(f)

    def case(cond, s3, s):
        return next(c for c in cases if c["condition"] == cond and float(c["confining_pressure_eff_Pa"]) == s3
                    and int(c["sample"]) == s)
    samples = sorted({int(c["sample"]) for c in cases})
    eps = [100 * float(case("T268", 3e6, s)["axial_strain_at_peak"]) for s in samples]
    m, se, n = fd.mean_se(eps)
    r = rows["eps_peak_T268_3"]
    assert r["n"] == n == 5 and abs(r["mean"] - m) < 1e-12 and abs(r["se"] - se) < 1e-12, (r, m, se)
    rise = [float(case("T268", 3e6, s)["peak_q_Pa"]) / float(case("T268", 1e6, s)["peak_q_Pa"]) - 1 for s in samples]
    r = rows["rise_T268"]
    assert abs(r["mean"] - fd.mean_se(rise)[0]) < 1e-12, (r["mean"], rise)
    env = next(e for e in fits["envelopes"] if e["condition"] == "clean")["effective"]["per_sample"]
    r = rows["phi_eff_clean"]
    assert abs(r["mean"] - fd.mean_se([p["phi_deg"] for p in env])[0]) < 1e-12
    t = next(x for x in targets if x["id"] == "phi_eff_clean")
    assert r["z"] == score.zval(t, r["mean"], rules["cap_z"])
    lo_ci, hi_ci = r["mean"] - fd.t95(5) * r["se"], r["mean"] + fd.t95(5) * r["se"]
    expect = (score.MET if t["lo"] <= lo_ci and hi_ci <= t["hi"] else
              score.MISSED if hi_ci < t["lo"] or lo_ci > t["hi"] else score.OPEN)
    assert r["verdict"] == expect, (r, t["lo"], t["hi"])
    print("score: docs/table1/literal's ε_a at peak, T268's rise and the clean φ' as read from cases.csv and fits.json")

# A published folder that keeps its cases' runs (docs/table1: cases/<case>/summary.json and
# timeseries.csv.gz) gives the runs' summaries and series, so the excess pore pressure's history
# (its strain of max u, its decline) can be scored from it; without them, the cases.csv row alone.
import gzip  # noqa: E402

with tempfile.TemporaryDirectory() as d:
    with open(os.path.join(d, "fits.json"), "w") as f:
        json.dump({"envelopes": [{"condition": "T268", "series": ["temperature"]}]}, f)
    head = ("case,condition,sample,T_K,back_pressure_Pa,S_Hb,confining_pressure_eff_Pa,peak_q_Pa,"
            "axial_strain_at_peak,max_excess_pore_pressure_Pa\n")
    with open(os.path.join(d, "cases.csv"), "w") as f:
        f.write(head + "T268_1MPa_s1,T268,1,268,1e7,0.25,1e6,1.1e6,0.002,9e5\n"
                + "T268_1MPa_s2,T268,2,268,1e7,0.25,1e6,1.2e6,0.003,8e5\n")
    bare = {c["name"]: c for c in score.published_cases(d)}
    assert bare["T268_1MPa_s1"]["ts"] is None and "axial_strain_at_max_excess_pore_pressure" not in bare["T268_1MPa_s1"]["summary"]
    run = os.path.join(d, "cases", "T268_1MPa_s1")
    os.makedirs(run)
    with open(os.path.join(run, "summary.json"), "w") as f:
        json.dump({"status": "completed", "peak_q_Pa": 1.1e6, "axial_strain_at_peak": 0.002,
                   "axial_strain_at_max_excess_pore_pressure": 0.0075, "residual_q_Pa": 8e5}, f)
    with gzip.open(os.path.join(run, "timeseries.csv.gz"), "wt") as f:
        f.write("axial_strain,q_Pa,p_Pa,p_eff_Pa,u_excess_mean_Pa\n0,0,1e6,1e6,0\n0.0075,1e6,1e6,5e5,9e5\n"
                "0.15,8e5,1e6,7e5,3e5\n")
    kept = {c["name"]: c for c in score.published_cases(d)}
    k1 = kept["T268_1MPa_s1"]
    assert k1["summary"]["axial_strain_at_max_excess_pore_pressure"] == 0.0075, k1
    assert k1["ts"]["u_excess_mean_Pa"] == [0.0, 9e5, 3e5], k1["ts"]
    assert kept["T268_1MPa_s2"]["ts"] is None  # no run kept for it: its cases.csv row
print("score: a published folder's kept runs (summary and gzipped series) are read, its bare rows otherwise")
