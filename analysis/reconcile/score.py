#!/usr/bin/env python3
"""The scorecard (docs/studies/reconcile/scorecard.toml) applied to campaigns: each target's
statistic over the samples, its verdict (met / missed / not resolved), the normalised misfit
and the count of targets met. On the reconciliation study's folder (analysis/reconcile/run.sh)
it scores every run and estimates the factors' main effects and two-factor alias chains with
their standard errors over the samples (paired: every run uses the same samples).

    python3 analysis/reconcile/score.py runs/reconcile --design [--publish docs/studies/reconcile]
    python3 analysis/reconcile/score.py docs/table1 runs/table1_literal ...   # whole campaigns

--design applies the study's registered exclusions (docs/studies/reconcile/design.md: targets
that need the residual stage, which the study's 5 % runs do not reach, or cases it does not run).
Pure python for the numbers; the figures need matplotlib (scripts/python-with-matplotlib).
"""
import argparse
import csv
import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
import findings as fd  # noqa: E402
import mhbs_run as mr  # noqa: E402
import report  # noqa: E402

try:
    import tomllib
except ImportError:  # python < 3.11
    tomllib = None

SCORECARD = os.path.join(HERE, "..", "..", "docs", "studies", "reconcile", "scorecard.toml")
# Registered with the design (docs/studies/reconcile/design.md): the study's runs stop at 5 %
# axial strain and have no 2 MPa and no back-pressure series, so these are not scored there.
DESIGN_EXCLUDED = {"eps_peak_T268_2", "u_decline_T268", "eps_umax_T268",
                   "finding:§6.1 strain softening", "finding:§6.1 excess pore pressure rises",
                   "finding:§6.1 the bonded samples' residual q", "finding:§6.2 higher back pressure",
                   "finding:§6.2 pore-pressure histories", "finding:§6.2 total φ and c increase with back pressure"}
MET, MISSED, OPEN, MIXED = "met", "missed", "not resolved", "mixed"  # mixed: a finding, not met
# The runs whose case folders were lost after they were scored (README.md): run again, each must
# reproduce its published score (rescored.csv).
RUN_AGAIN = {f"run{k:02d}" for k in range(1, 10)}


def load_scorecard(path=SCORECARD):
    if tomllib is None:
        mr.fail("python 3.11 (tomllib) is needed to read the scorecard")
    with open(path, "rb") as f:
        sc = tomllib.load(f)
    return sc["target"], sc.get("rules", {})


def excluded(tid, exclude):
    """A target id is excluded by an entry equal to it or, for findings, by the start of its text."""
    return any(tid.startswith(e) for e in exclude)


class Campaign:
    """A campaign folder's finished cases and fits, and per-sample statistics over them."""

    def __init__(self, folder):
        self.folder = folder
        if os.path.exists(os.path.join(folder, "manifest.json")):
            self.man, self.fits, self.cases = report.load(folder)
        else:  # a published folder (docs/table1): cases.csv and fits.json, no time series
            self.man, self.fits, self.cases = {}, report.read_json(os.path.join(folder, "fits.json"), "a published campaign"), \
                published_cases(folder)
        self.ens = fd.Ensemble(self.cases)
        self.failed = [c["name"] for c in self.cases if c["summary"] is None]

    def failed_for(self, t):
        """The campaign's cases of a target that did not complete (every case of its condition, or
        of its condition and sigma_3' for a per-case target)."""
        s3 = t.get("sigma3_MPa")
        return [c["name"] for c in self.cases if c["summary"] is None and c["condition"] == t.get("condition")
                and (t["measure"] != "case" or s3 is None or c["s3_Pa"] == s3 * 1e6)]

    def per_sample(self, t):
        """{sample: value} of a target's quantity; None when the campaign has none of its cases (not a
        target here); a string naming why it cannot be formed (the form does not describe the data,
        or its cases failed or are missing: scorecard.toml, such a target enters at the cap)."""
        v = self._per_sample(t)
        if v is None and self.failed_for(t):
            return "failed or missing cases: " + ", ".join(self.failed_for(t))
        return v

    def _per_sample(self, t):
        m, ens = t["measure"], self.ens
        if m == "envelope":
            for env in self.fits.get("envelopes", []):  # the fit failed: the statistic cannot be formed
                if env.get("condition") == t["condition"] and "error" in env.get(t["envelope"], {}):
                    return f"{t['envelope']} envelope: {env[t['envelope']]['error']}"
            e = fd.envelope_per_sample(self.fits, t["condition"], t["envelope"])
            i = 0 if t["parameter"] == "phi_deg" else 1
            return {s: v[i] for s, v in e.items()} or None
        if m == "sr":
            sr = self.fits.get("santamarina_ruppel", {})
            ok, r2 = fd.sr_described(sr)
            if not ok:
                return f"eq. 30 fits worse than the data's mean (R² = {r2:.2f})"
            return fd.sr_per_sample(sr, t["parameter"]) or None
        scale = t.get("scale", 1.0)
        if m == "case":
            key = (t["condition"], t["sigma3_MPa"] * 1e6)
            if key not in ens.values:
                return None
            return {s: scale * c["summary"][t["quantity"]] for s, c in ens.values[key].items()
                    if math.isfinite(c["summary"].get(t["quantity"], math.nan))}
        if m == "case_mean":
            if t["condition"] not in ens.info:
                return None
            v = ens.over_s3(t["condition"], lambda c: c["summary"].get(t["quantity"]))
            return {s: scale * x for s, x in v.items()} or None
        if m == "s3_trend":
            if t["condition"] not in ens.info:
                return None
            return ens.s3_trend(t["condition"], t["quantity"]) or None
        if m == "u_decline":
            if t["condition"] not in ens.info:
                return None

            def dec(c):
                u = (c.get("ts") or {}).get("u_excess_mean_Pa")
                return 1 - u[-1] / max(u) if u and max(u) > 0 else None
            return ens.over_s3(t["condition"], dec) or None
        raise ValueError(f"scorecard: unknown measure {m!r} of target {t['id']}")


def score(camp, targets, rules, exclude=()):
    """[(id, what, verdict, mean, se, n, z, per_sample z)] and the list of findings' rows."""
    cap = rules.get("cap_z", 5.0)
    rows = []
    for t in targets:
        if t["kind"] == "finding":
            for text, v, ev in fd.findings(camp.cases, camp.fits):
                tid = "finding:" + text
                if excluded(tid, exclude) or v == fd.NODATA:
                    continue
                verdict = (MET if v == fd.REPRODUCED else MISSED if v in (fd.CONTRADICTED, fd.UNDESCRIBED)
                           else MIXED if v == fd.MIXED else OPEN)
                rows.append({"id": tid, "what": text, "verdict": verdict, "finding_verdict": v, "evidence": ev,
                             "mean": math.nan, "se": math.nan, "n": 0, "z": None, "z_samples": {}})
            continue
        if excluded(t["id"], exclude):
            continue
        vals = camp.per_sample(t)
        row = {"id": t["id"], "what": t["what"], "evidence": "", "z_samples": {}}
        if vals is None:
            continue  # the campaign lacks the cases: not a target here
        if isinstance(vals, str):  # the statistic cannot be formed
            row.update(verdict=MISSED, mean=math.nan, se=math.nan, n=0, evidence=vals,
                       z=cap if "value" in t else None)
            rows.append(row)
            continue
        m, se, n = fd.mean_se(vals)
        if t["kind"] == "band":
            v = fd.band(m, se, t["lo"], t["hi"], n)
        else:
            v = fd.direction(m, se, t["sign"], n)
        row.update(verdict=MET if v == fd.REPRODUCED else MISSED if v == fd.CONTRADICTED else OPEN, mean=m, se=se, n=n,
                   evidence=fd.note_se(m, se, n))
        if t["kind"] == "band" and "value" in t:
            row["z"] = zval(t, m, cap)
            row["z_samples"] = {s: zval(t, x, cap) for s, x in vals.items()}
        else:
            row["z"] = None
        rows.append(row)
    return rows


def published_cases(folder):
    """report.load's case records from a published folder's cases.csv (its columns are the
    summary's keys; the conditions' series come from fits.json's envelopes). Where the folder
    also keeps a case's run (cases/<case>/summary.json and its time series, as docs/table1 does),
    the summary and series are that run's, so the targets on the excess pore pressure's history
    can be formed."""
    fits = report.read_json(os.path.join(folder, "fits.json"), "a published campaign")
    series = {e["condition"]: e.get("series", []) for e in fits.get("envelopes", [])}
    out = []
    with open(os.path.join(folder, "cases.csv")) as f:
        for r in csv.DictReader(f):
            summ = {}
            for k, v in r.items():
                try:
                    summ[k] = float(v)
                except (TypeError, ValueError):
                    pass
            summ["status"] = "completed"
            kept, ts = report.read_run(os.path.join(folder, "cases", r["case"]))
            summ = kept or summ
            out.append({"name": r["case"], "condition": r["condition"], "sample": int(r["sample"]),
                        "s3_Pa": float(r["confining_pressure_eff_Pa"]), "T_K": float(r["T_K"]),
                        "P_Pa": float(r["back_pressure_Pa"]), "S_Hb": float(r["S_Hb"]),
                        "series": series.get(r["condition"], []), "summary": summ, "ts": ts, "state": "done"})
    return out


def zval(t, m, cap):
    v = t["value"]
    z = (m - v) / (t["hi"] - v) if m >= v else (m - v) / (v - t["lo"])
    return max(-cap, min(cap, z))


def summary(rows):
    """(met, scored, misfit) of one campaign's rows."""
    zs = [r["z"] for r in rows if r["z"] is not None]
    mis = math.sqrt(sum(z * z for z in zs) / len(zs)) if zs else math.nan
    return sum(r["verdict"] == MET for r in rows), len(rows), mis


def misfit_per_sample(rows, cap):
    """{sample: misfit} from the per-sample z of the band targets (a target that cannot be formed
    enters every sample at the cap)."""
    samples = sorted({s for r in rows for s in r["z_samples"]})
    out = {}
    for s in samples:
        zs = []
        for r in rows:
            if r["z"] is None:
                continue
            zs.append(r["z_samples"].get(s, cap) if r["z_samples"] else cap)
        out[s] = math.sqrt(sum(z * z for z in zs) / len(zs)) if zs else math.nan
    return out


# ------------------------------------------------------------------- the fractional factorial
def design_levels(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    cols = [c for c in rows[0] if c != "run"]
    lows = {c: rows[0][c] for c in cols}  # run01 is every factor at its low level
    return {r["run"]: {c.split("_", 1)[0]: (-1 if r[c] == lows[c] else 1) for c in cols} for r in rows}, cols


def words():
    """The 15 effect columns of the 2^4 base (A-D) with their alias chains under E = ABC, F = BCD."""
    import itertools
    group = ["", "ABCE", "BCDF", "ADEF"]

    def mul(a, b):
        return "".join(sorted(set(a) ^ set(b)))
    out = []
    for k in range(1, 5):
        for w in itertools.combinations("ABCD", k):
            w = "".join(w)
            al = sorted({mul(w, g) for g in group}, key=lambda x: (len(x), x))
            short = [a for a in al if len(a) <= 2]
            out.append((w, " = ".join(short) if short else " = ".join(al) + " (3-factor interactions only)"))
    return out


def is_main(chain):
    """A main effect's chain starts with its factor (E = ABC and F = BCD included)."""
    return len(chain.split(" = ")[0].split(" ")[0]) == 1


def chain_order(chain):
    """The main effects A-F first, then the two-factor chains, then the 3-factor-only columns."""
    return not is_main(chain), "3-factor" in chain, chain


def effect(levels, values, w):
    """(1/8) sum_r sign_r(w) y_r over the 16 runs, from {run: y}; None if a run is missing."""
    if any(r not in values for r in levels):
        return None
    tot = 0.0
    for r, lv in levels.items():
        s = 1
        for ch in w:
            s *= lv[ch]
        tot += s * values[r]
    return tot / (len(levels) / 2)


def resolved(m, se, n):
    """An effect beyond t95(n) standard errors over its n samples (design.md: 4.30 SE at 3)."""
    return fd._resolvable(m, se, n) and abs(m) > fd.t95(n) * se


def ranked(scores):
    """The runs best first by the registered rule (scorecard.toml): most targets met, then the lower
    misfit, from {run: rows}."""
    return sorted(scores, key=lambda r: (-summary(scores[r])[0], summary(scores[r])[2], r))


def effects(levels, per_run_samples, w):
    """Mean ± SE over the samples of an effect computed sample by sample."""
    samples = sorted(set.intersection(*(set(v) for v in per_run_samples.values()))) if per_run_samples else []
    es = []
    for s in samples:
        e = effect(levels, {r: v[s] for r, v in per_run_samples.items()}, w)
        if e is not None:
            es.append(e)
    return fd.mean_se(es)


RESPONSES = [  # (name, unit, function(campaign) -> {sample: value})
    ("phi_eff_clean", "deg", lambda c: {s: v[0] for s, v in fd.envelope_per_sample(c.fits, "clean", "effective").items()}),
    ("phi_eff_T268", "deg", lambda c: {s: v[0] for s, v in fd.envelope_per_sample(c.fits, "T268", "effective").items()}),
    ("phi_eff_T283_S25", "deg", lambda c: {s: v[0] for s, v in fd.envelope_per_sample(c.fits, "T283_S25", "effective").items()}),
    ("phi_eff_S50", "deg", lambda c: {s: v[0] for s, v in fd.envelope_per_sample(c.fits, "S50", "effective").items()}),
    ("c_tot_S50", "MPa", lambda c: {s: v[1] / 1e6 for s, v in fd.envelope_per_sample(c.fits, "S50", "total").items()}),
    ("sr_exponent", "", lambda c: fd.sr_per_sample(c.fits.get("santamarina_ruppel", {}), "c")),
    ("rise_T268", "%", lambda c: {s: 100 * v for s, v in c.ens.s3_trend("T268", "peak_q_Pa").items()}),
    ("peak_q_T268_1MPa", "MPa", lambda c: {s: x["summary"]["peak_q_Pa"] / 1e6 for s, x in c.ens.values.get(("T268", 1e6), {}).items()}),
    ("peak_q_T268_3MPa", "MPa", lambda c: {s: x["summary"]["peak_q_Pa"] / 1e6 for s, x in c.ens.values.get(("T268", 3e6), {}).items()}),
    ("eps_peak_T268_3MPa", "%", lambda c: {s: 100 * x["summary"]["axial_strain_at_peak"] for s, x in c.ens.values.get(("T268", 3e6), {}).items()}),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", nargs="+", help="a study folder of runNN campaigns (--design), or campaign folders")
    ap.add_argument("--design", action="store_true", help="score the study's runs with its registered exclusions")
    ap.add_argument("--scorecard", default=SCORECARD)
    ap.add_argument("--publish", metavar="DIR", help="write scores.csv, effects.csv, scores.md and the figures there")
    a = ap.parse_args()
    targets, rules = load_scorecard(a.scorecard)
    cap = rules.get("cap_z", 5.0)
    out = a.publish or (a.folders[0] if a.design else None)
    if a.design:
        study = a.folders[0]
        levels, cols = design_levels(os.path.join(HERE, "..", "..", "docs", "studies", "reconcile", "design.csv"))
        camps, partial = {}, {}
        for r in sorted(levels):
            d = os.path.join(study, r)
            if not os.path.exists(os.path.join(d, "fits.json")):
                continue
            done, total = run_progress(d)
            if done < total:  # a run still going (or to be resumed) is not scored yet
                partial[r] = f"{done} of {total} cases ended"
                continue
            camps[r] = Campaign(d)
        scored = {r: score(c, targets, rules, DESIGN_EXCLUDED) for r, c in camps.items()}
        # the published rows, read once before scores.csv is rewritten: the runs not scored now keep
        # theirs, the runs scored again are checked against theirs
        earlier = published_scores(os.path.join(a.publish, "scores.csv")) if a.publish else {}
        kept = {r: rows for r, rows in earlier.items() if r not in camps}
        rescored = record_rescored(os.path.join(a.publish, "rescored.csv"), earlier, scored) if a.publish else None
        design_report(levels, cols, camps, scored, rules, out, cap, partial, kept, rescored, targets)
    else:
        for folder in a.folders:
            rows = score(Campaign(folder), targets, rules)
            met, scored, mis = summary(rows)
            print(f"{folder}: {met} of {scored} targets met, normalised misfit {mis:.2f}")
            print(mr.md_table(["target", "verdict", "mean ± SE (n)", "z"],
                              [[r["what"], r["verdict"], pm(r), fmtz(r["z"])] for r in rows]))


def pm(r):
    if r["n"] == 0:
        return r.get("evidence") or "–"
    s = f"{r['mean']:.4g} ± {r['se']:.2g} ({r['n']})" if math.isfinite(r["se"]) else f"{r['mean']:.4g} ({r['n']})"
    return s + (f"; {r['evidence']}" if r.get("evidence") else "")


def fmtz(z):
    return "–" if z is None else f"{z:+.2f}"


def published_scores(path):
    """{run: rows} of an earlier published scores.csv: their targets' verdicts and z, not their
    per-sample values. A run not scored now (its case folders lost, not yet run again) keeps them:
    it counts in the table but not in an effect."""
    if not os.path.exists(path):
        return {}
    kept = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            z = float(r["z"]) if r["z"] not in ("", None) else None
            kept.setdefault(r["run"], []).append({"id": r["target"], "verdict": r["verdict"], "mean": float(r["mean"]),
                                                  "se": float(r["se"]), "n": int(r["samples"]), "z": z,
                                                  "z_samples": {}, "csv": r})
    return kept


def same_score(earlier, rows):
    """The targets whose verdict, mean, SE or z differ between a run's published rows (published_scores)
    and its rows scored now: [] when the run reproduces its published score."""
    def eq(a, b):
        if a is None or b is None:
            return a is None and b is None
        return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= 1e-12 * max(abs(a), abs(b), 1e-300)
    now = {r["id"]: r for r in rows}
    diff = []
    for e in earlier:
        r = now.pop(e["id"], None)
        if r is None or r["verdict"] != e["verdict"] or not all(eq(r[k], e[k]) for k in ("mean", "se", "z")):
            diff.append(e["id"])
    return diff + sorted(now)


def record_rescored(path, earlier, scored):
    """rescored.csv: each run scored earlier and scored again from new case folders (runs 01-09, whose
    folders were lost), with the targets that differ. A run's row is written once, when it is first
    scored again (later scorings compare it with itself), and kept."""
    rows = {}
    if os.path.exists(path):
        with open(path) as f:
            rows = {r["run"]: r for r in csv.DictReader(f)}
    for r in sorted(scored):
        if r in RUN_AGAIN and r in earlier and r not in rows:
            diff = same_score(earlier[r], scored[r])
            rows[r] = {"run": r, "targets": len(earlier[r]), "reproduced": "yes" if not diff else "no",
                       "differing_targets": " ".join(diff)}
    if rows:
        with open(path, "w", newline="") as f:
            wr = csv.DictWriter(f, ["run", "targets", "reproduced", "differing_targets"])
            wr.writeheader()
            wr.writerows(rows[r] for r in sorted(rows))
    return rows


def run_progress(folder):
    """(cases ended, cases) of a campaign folder from its manifest.json: done or failed (a failed case
    is scored as one, its targets at the cap); pending, running or interrupted ones are not ended."""
    with open(os.path.join(folder, "manifest.json")) as f:
        m = json.load(f)
    cases = m.get("cases", m) if isinstance(m, dict) else m
    cases = list(cases.values()) if isinstance(cases, dict) else cases
    return sum(1 for c in cases if c.get("state") in ("done", "failed")), len(cases)


def design_report(levels, cols, camps, scored, rules, out, cap, partial=None, kept=None, rescored=None, targets=()):
    """scores.md, scores.csv, effects.csv and the figure from every run's rows, {run: score()}."""
    runs = sorted(levels)
    kept = {r: rows for r, rows in (kept or {}).items() if r in levels and r not in scored}
    again = f"; {len(kept)} of them scored earlier and running again" if kept else ""
    lines = [f"# Reconciliation study: scores ({len(camps) + len(kept)} of {len(runs)} runs scored{again})\n",
             "Generated by `analysis/reconcile/score.py runs/reconcile --design --publish docs/studies/reconcile` "
             "against `scorecard.toml`.\n"]
    # per run
    head = ["run"] + [c.split("_", 1)[1].replace("_", " ") for c in cols] + ["met", "scored", "misfit", "failed cases"]
    table, csv_rows = [], []
    for r in runs:
        lv = levels[r]
        names = [c for c in cols]
        if r in kept:  # scored earlier; its per-sample data is being run again
            met, n, mis = summary(kept[r])
            table.append([r] + ["+" if lv[c.split("_", 1)[0]] > 0 else "−" for c in names] +
                         [str(met), str(n), f"{mis:.2f}", "published earlier; running again"])
            csv_rows += [[row["csv"][k] for k in ["run"] + [c.split("_", 1)[0] for c in names] +
                          ["target", "verdict", "mean", "se", "samples", "z"]] for row in kept[r]]
            continue
        if r not in scored:
            state = f"incomplete ({partial[r]})" if partial and r in partial else "not run"
            table.append([r] + ["+" if lv[c.split("_", 1)[0]] > 0 else "−" for c in names] + [state, "", "", ""])
            continue
        met, n, mis = summary(scored[r])
        table.append([r] + ["+" if lv[c.split("_", 1)[0]] > 0 else "−" for c in names] +
                     [str(met), str(n), f"{mis:.2f}", ", ".join(camps[r].failed) or "none"])
        for row in scored[r]:
            csv_rows.append([r] + [lv[c.split("_", 1)[0]] for c in names] +
                            [row["id"], row["verdict"], row["mean"], row["se"], row["n"],
                             "" if row["z"] is None else row["z"]])
    lines += ["## Every run's score\n", "Levels: − low, + high (design.csv). *met* counts the targets met of those "
              "scored; *misfit* is sqrt(mean z²) over the band targets with a manuscript value.\n", mr.md_table(head, table)]
    both = {**kept, **scored}
    order = ranked(both)
    if order:
        b = order[0]
        lines.append(f"\n**Best by the registered rule** (most targets met, then lowest misfit): {b} "
                     f"({summary(both[b])[0]} met, misfit {summary(both[b])[2]:.2f}).\n")
    if rescored:
        same = [r for r, v in sorted(rescored.items()) if v["reproduced"] == "yes"]
        other = [f"{r} differs in {v['differing_targets']}" for r, v in sorted(rescored.items()) if v["reproduced"] != "yes"]
        lines.append("**Run again and scored against the published rows** (`rescored.csv`; runs 01–09, whose first "
                     "case folders were lost): "
                     + (f"{', '.join(same)} reproduce their published scores (every target's verdict, mean, SE and z)"
                        if same else "")
                     + ("; " if same and other else "") + "; ".join(other) + ".\n")
    # effects
    per_run = {}
    for r, rows in scored.items():
        per_run.setdefault("misfit", {})[r] = misfit_per_sample(rows, cap)
    for name, unit, fn in RESPONSES:
        for r, c in camps.items():
            v = fn(c)
            if v:
                per_run.setdefault(name, {})[r] = v
    counts = {r: summary(both[r])[0] for r in both}
    # a response that a run lacks on every sample (a failed envelope) has no effect: named, not dropped
    missing = {name: sorted(r for r in levels if r not in per_run.get(name, {}))
               for name in ["misfit"] + [n for n, _, _ in RESPONSES]}
    missing = {k: v for k, v in missing.items() if v}
    eff_rows, eff_csv = [], []
    ws = sorted(words(), key=lambda wc: chain_order(wc[1]))
    for w, chain in ws:
        cells = [chain]
        e_count = effect(levels, counts, w) if len(counts) == len(levels) else None
        cells.append("–" if e_count is None else f"{e_count:+.2f}")
        for name in ["misfit"] + [n for n, _, _ in RESPONSES]:
            pr = per_run.get(name, {})
            if len(pr) < len(levels):
                cells.append("–")
                continue
            m, se, n = effects(levels, pr, w)
            res = resolved(m, se, n)
            cells.append((f"**{m:+.3g} ± {se:.2g}**" if res else f"{m:+.3g} ± {se:.2g}") if math.isfinite(se) else "–")
            eff_csv.append([w, chain, name, m, se, n, int(res)])
        eff_rows.append(cells)
    lines += ["\n## Effects (high − low), mean ± SE over the samples\n",
              "Each effect is computed sample by sample over the 16 runs (the same samples in every run) and averaged; "
              "two-factor interactions are aliased in chains (resolution IV; E = ABC, F = BCD). Factors: " +
              "; ".join(f"{c.split('_', 1)[0]} = {c.split('_', 1)[1].replace('_', ' ')}" for c in cols) +
              ". In bold: resolved, beyond t95(n) standard errors (4.30 at 3 samples). The count of targets met has no "
              "standard error (it is formed from the ensemble).\n",
              mr.md_table(["effect (alias chain)", "targets met"] + ["misfit"] + [n for n, _, _ in RESPONSES], eff_rows)]
    if missing:
        lines.append("\nNo effect (–) where a run has no value on any sample: " +
                     "; ".join(f"{k}: {', '.join(v)}" for k, v in sorted(missing.items())) + ".\n")
    # per target verdicts across runs
    ids = []
    for r in runs:
        for row in both.get(r, []):
            if row["id"] not in ids:
                ids.append(row["id"])
    tv = []
    for tid in ids:
        cells = [tid.replace("finding:", "F: ")[:70]]
        for r in runs:
            row = next((x for x in both.get(r, []) if x["id"] == tid), None)
            cells.append("–" if row is None else {"met": "✓", "missed": "✗", "not resolved": "·", "mixed": "~"}[row["verdict"]])
        tv.append(cells)
    lines += ["\n## Each target in each run (✓ met, ✗ missed, · not resolved, ~ mixed)\n", mr.md_table(["target"] + runs, tv)]
    # the numbers behind the verdicts: each quantitative target's mean over the samples, run by run
    qids = [tid for tid in ids if not tid.startswith("finding:")]
    value = {t["id"]: t.get("value") for t in targets}
    qt = [["[M]"] + ["–" if value.get(q) is None else f"{value[q]:.4g}" for q in qids]]
    for r in runs:
        by = {x["id"]: x for x in both.get(r, [])}
        qt.append([r] + [("–" if q not in by or not math.isfinite(by[q]["mean"]) else f"{by[q]['mean']:.4g}")
                         + ("" if q not in by or by[q]["verdict"] != MET else " ✓") for q in qids])
    lines += ["\n## Each quantitative target's mean over the samples, run by run (✓ met)\n",
              "Units as in scorecard.toml: φ in degrees, c and b·q_max,c in Pa, ε_a at peak in %, the rise as a "
              "fraction.\n", mr.md_table(["run"] + qids, qt)]
    if out:
        os.makedirs(out, exist_ok=True)
        with open(os.path.join(out, "scores.md"), "w") as f:
            f.write("\n".join(lines))
        with open(os.path.join(out, "scores.csv"), "w", newline="") as f:
            wr = csv.writer(f)
            wr.writerow(["run"] + [c.split("_", 1)[0] for c in cols] + ["target", "verdict", "mean", "se", "samples", "z"])
            wr.writerows(csv_rows)
        with open(os.path.join(out, "effects.csv"), "w", newline="") as f:
            wr = csv.writer(f)
            wr.writerow(["word", "alias_chain", "response", "effect", "se", "samples", "resolved"])
            wr.writerows(eff_csv)
        plot_effects(out, eff_csv, missing)
        print(f"score: {os.path.join(out, 'scores.md')}")
    else:
        print("\n".join(lines))


def plot_effects(out, eff_csv, missing=None):
    if not eff_csv:
        return
    try:
        plt = mr.pyplot()
    except SystemExit:
        print("score: no matplotlib, no figure", file=sys.stderr)
        return
    names = ["misfit", "phi_eff_T283_S25", "phi_eff_S50", "sr_exponent", "rise_T268", "peak_q_T268_1MPa"]
    units = {n: u for n, u, _ in RESPONSES}

    def label(chain):
        return chain.split(" = ")[0] + " (3-factor only)" if "3-factor" in chain else chain

    fig, axes = plt.subplots(2, 3, figsize=(13, 7))
    for ax, name in zip(axes.flat, names):
        rows = sorted((r for r in eff_csv if r[2] == name), key=lambda r: chain_order(r[1]))
        if not rows:
            lacking = (missing or {}).get(name, [])
            ax.text(0.5, 0.5, "no effect: " + (", ".join(lacking) + " without a value on any sample" if lacking
                                               else "no values"), ha="center", va="center", fontsize=9,
                    transform=ax.transAxes, wrap=True)
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(name, fontsize=9)
            continue
        y = list(range(len(rows)))
        ax.barh(y, [r[3] for r in rows], xerr=[fd.t95(r[5]) * r[4] if math.isfinite(r[4]) else 0 for r in rows],
                color=["C0" if is_main(r[1]) else "C7" for r in rows], capsize=2)
        ax.set_yticks(y)
        ax.set_yticklabels([label(r[1]) for r in rows], fontsize=7)
        ax.axvline(0, color="k", lw=0.6)
        unit = units.get(name, "")
        ax.set_title(name + (f" [{unit}]" if unit else ""), fontsize=9)
        ax.invert_yaxis()
    n = max(r[5] for r in eff_csv)
    fig.suptitle(f"effects (high − low) ± t95·SE over {n} samples; blue: main effects, grey: alias chains", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "effects.png"), dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    main()
