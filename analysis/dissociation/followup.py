#!/usr/bin/env python3
"""The dissociation follow-up (docs/studies/dissociation/followup.md) from its run folders
(analysis/dissociation/followup.sh): criterion 1 on F3, the regime on F1 (heating, a = 1 → 100)
and F2 (both stimuli, a = 0.01 → 1, 600 h holds), the checks, and the step cap's effect against
the study's a = 1 runs. Writes followup_results.md, followup_cases.csv and (with matplotlib)
followup_hydrate.png.

    python3 analysis/dissociation/followup.py runs/dissociation_followup [--study runs/dissociation]
        [--publish docs/studies/dissociation]
"""
import argparse
import csv
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
sys.path.insert(0, HERE)  # first: this folder's report.py, not analysis/report.py
import mhbs_run as mr  # noqa: E402
import report as rp  # noqa: E402

SETS = {  # set: [(mode, q_hold, a)]
    "F1": [("heating", 0.7, a) for a in (1.0, 100.0)],
    "F2": [(mode, 0.7, a) for mode in rp.MODES for a in (0.01, 1.0)],
    "F3": [(mode, q, 1.0) for mode in rp.MODES for q in (0.8, 0.9, 0.95)],
}
F3_LEVELS = (0.8, 0.9, 0.95)
CAP_BAND = 0.02  # criterion 4: the paired difference of t_50 against the study's, relative


PUBLISHED = os.path.join(HERE, "..", "..", "docs", "studies", "dissociation")


def published_runs(path):
    """{(set, mode, q, a, k): case} of the runs of a published cases CSV (followup_cases.csv, or the
    study's cases.csv, whose rows have no set: ""): a run whose folder was lost keeps its published
    numbers (no time series: it is left out of the figure only)."""
    if not os.path.exists(path):
        return {}
    out = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            c = {"failed": r["failed"] == "1", "t_f": float(r["failure_time_s"]), "t_50": float(r["t50_s"]),
                 "strain_final": float(r["axial_strain_final_since_hold"]),
                 "dissociated": float(r["hydrate_dissociated_fraction"]), "energy": float(r["energy_imbalance_rel"]),
                 "methane": float(r["methane_imbalance_rel"]), "wall": float(r["wall_time_s"]), "ts": None}
            c["ok"] = c["energy"] < 1e-10 and c["methane"] < 1e-12
            key = (r.get("set", ""), r["mode"], float(r["q_hold_Pa"]) / 1e6, float(r["reacting_area_factor"]), int(r["sample"]))
            out[key] = c
    return out


def read_set(out, name, published=None):
    """{(mode, q, a, k): case} of the completed runs of one set (a run's folder first, else its
    published row), and {(mode, q, k): peak} of the runs stopped because q_hold is above what the
    sample carries."""
    cases, beyond = {}, {}
    published = published or {}
    for mode, q, a in SETS[name]:
        for k in rp.SAMPLES:
            folder = os.path.join(out, name, rp.case_name(mode, q, a, k))
            c = rp.read_case(folder) or published.get((name, mode, q, a, k))
            if c:
                cases[(mode, q, a, k)] = c
            p = rp.unreachable_peak(folder)
            if p is not None:
                beyond[(mode, q, k)] = p
    return cases, beyond


def study_t50(study, published, mode, k):
    """t_50 [s] of the study's a = 1, q_hold = 0.7 MPa run: from its folder, or, where that is
    gone, from the study's published cases.csv (`published`: the same number, written from that folder)."""
    c = rp.read_case(os.path.join(study, rp.case_name(mode, 0.7, 1.0, k))) or published.get(("", mode, 0.7, 1.0, k))
    return c["t_50"] if c else math.nan


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", nargs="?", help="the follow-up's folder (analysis/dissociation/followup.sh)")
    ap.add_argument("--published-keys", action="store_true",
                    help="print the runs of followup_cases.csv as 'SET MODE Q_MPa A K', one a line (followup.sh skips them)")
    ap.add_argument("--study", default="runs/dissociation", help="the study's folder, for criterion 4")
    ap.add_argument("--publish", help="write followup_results.md, followup_cases.csv and the figure here")
    args = ap.parse_args()
    if args.published_keys:
        for s, mode, q, a, k in sorted(published_runs(os.path.join(PUBLISHED, "followup_cases.csv"))):
            print(f"{s} {mode} {q:g} {a:g} {k}")
        return
    if not args.out:
        ap.error("the follow-up's folder is required")
    dest = args.publish or args.out
    os.makedirs(dest, exist_ok=True)
    published = published_runs(os.path.join(PUBLISHED, "followup_cases.csv"))
    sets = {name: read_set(args.out, name, published) for name in SETS}
    planned = sum(len(v) * len(rp.SAMPLES) for v in SETS.values())
    done = sum(len(c) for c, _ in sets.values())
    stopped = sum(len(b) for _, b in sets.values())
    lines = ["# Time to failure under dissociation: the follow-up's results", "",
             f"The registered design and its criteria: [followup.md](followup.md). {done} of {planned} runs completed"
             + (f", {stopped} stopped before the hold because q_hold is above what the sample carries" if stopped else "")
             + "; a missing run is shown as such.", ""]
    bad = [f"{name}/{rp.case_name(*key)} (energy {c['energy']:.2g}, methane {c['methane']:.2g})"
           for name, (cases, _) in sets.items() for key, c in sorted(cases.items()) if not c["ok"]]
    worst = max((c["methane"] for cases, _ in sets.values() for c in cases.values()), default=math.nan)
    lines += ["**Checks** (criterion 3: energy < 1e-10, methane < 1e-12): "
              + (f"missed by {', '.join(bad)} (excluded)." if bad else "met by every completed run." if done else "no run yet.")
              + (f" Largest methane imbalance: {worst:.2g}." if math.isfinite(worst) else ""), ""]
    with open(os.path.join(dest, "followup_cases.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["set", "mode", "q_hold_Pa", "reacting_area_factor", "sample", "failed", "failure_time_s", "t50_s",
                    "axial_strain_final_since_hold", "hydrate_dissociated_fraction", "energy_imbalance_rel",
                    "methane_imbalance_rel", "wall_time_s"])
        for name, (cases, _) in sets.items():
            for (mode, q, a, k), c in sorted(cases.items()):
                w.writerow([name, mode, q * 1e6, a, k, int(c["failed"]), c["t_f"], c["t_50"], c["strain_final"],
                            c["dissociated"], c["energy"], c["methane"], c["wall"]])
    # criterion 1 on F3
    cases3, beyond3 = sets["F3"]
    valid3 = {key: c for key, c in cases3.items() if c["ok"]}
    rows = rp.failure_rows(cases3, beyond3, F3_LEVELS, with_t50=False)
    lines += ["## Time to failure against q_hold (F3, a = 1; criterion 1)", "",
              mr.md_table(["stimulus", "q_hold [MPa]", "runs", "failed", "t_f (mean ± SE)",
                           "axial strain since the hold at the end, s1 / s2 / s3"], rows), "",
              mr.md_table(["stimulus", "q_hold [MPa]", "Δt_f (mean ± SE)", "verdict"],
                          rp.failure_claims(valid3, beyond3, F3_LEVELS))]
    # criterion 2 on F1 and F2
    c1, _ = sets["F1"]
    c2, _ = sets["F2"]
    rrows = rp.regime_rows(c1, {k: c for k, c in c1.items() if c["ok"]}, ((1.0, 100.0),), modes=("heating",))
    rrows += rp.regime_rows(c2, {k: c for k, c in c2.items() if c["ok"]}, ((0.01, 1.0),))
    t50 = [[name, mode, f"{a:g}", " / ".join(rp.fmt(c["t_50"], 1 / 3600) + " h" if c else "—"
                                            for c in (cases.get((mode, 0.7, a, k)) for k in rp.SAMPLES))]
           for name, (cases, _) in (("F1", sets["F1"]), ("F2", sets["F2"])) for mode, q, a in SETS[name]]
    lines += ["", "## Regime at q_hold = 0.7 MPa (criterion 2: S = Δ ln t_50 / Δ ln a)", "",
              "F1 (heating, 1 → 100) and F2 (both stimuli, 0.01 → 1, 600 h holds):", "",
              mr.md_table(["stimulus", "a", "samples", "S (mean ± SE)",
                           "hydrate gone by the end (mean; descriptive)", "regime"], rrows), "",
              mr.md_table(["set", "stimulus", "a", "t_50, s1 / s2 / s3"], t50)]
    # criterion 4: the cap's effect on t_50 at a = 1, paired against the study's runs
    crows = []
    study = published_runs(os.path.join(PUBLISHED, "cases.csv"))
    for mode in rp.MODES:
        d = []
        for k in rp.SAMPLES:
            new = c2.get((mode, 0.7, 1.0, k))
            old = study_t50(args.study, study, mode, k)
            if new and math.isfinite(new["t_50"]) and math.isfinite(old):
                d.append(new["t_50"] / old - 1)
        verdict = ("—" if len(d) < len(rp.SAMPLES) else
                   "within ±2 % on every sample" if max(abs(x) for x in d) <= CAP_BAND else
                   "outside ±2 % on a sample: the [0.01, 1] verdict carries this limitation")
        crows.append([mode, " / ".join(f"{x * 100:+.2f} %" for x in d) or "—", verdict])
    lines += ["", "## The 1 h step cap against the study's 10 min (criterion 4, a = 1, t_50)", "",
              mr.md_table(["stimulus", "paired difference, s1 / s2 / s3", "verdict"], crows)]
    lines += rp.wall_time_note([c["wall"] for cases, _ in sets.values() for c in cases.values()],
                               "one at a time beside the reconciliation study's runs")
    rp.write_lines(os.path.join(dest, "followup_results.md"), lines)
    figure(c2, dest)


def figure(cases, dest):
    """The hydrate remaining against time at a = 0.01 and 1 (F2), every sample, log time."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print("(no figure: matplotlib is missing; scripts/python-with-matplotlib)")
        return
    if not cases:
        return
    plt = mr.pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, mode in zip(axes, rp.MODES):
        for j, a in enumerate((0.01, 1.0)):
            for k in rp.SAMPLES:
                c = cases.get((mode, 0.7, a, k))
                if not c or not c["ts"]:  # a published run whose folder was lost has no series
                    continue
                t = [max(x, 1.0) / 3600 for x in c["ts"]["t_s"]]
                ax.plot(t, c["ts"]["hydrate_fraction_remaining"], color=f"C{j}", lw=1,
                        label=f"a = {a:g}" if k == 1 else None)
        ax.axhline(0.5, color="0.5", lw=0.8, ls="--")
        ax.set_xscale("log")
        lost = sum(1 for k in rp.SAMPLES for a in (0.01, 1.0) if (c := cases.get((mode, 0.7, a, k))) and not c["ts"])
        ax.set_title(f"{mode}, q_hold 0.7 MPa (F2; every sample run so far"
                     + (f"; {lost} published without a series left out" if lost else "") + ")", fontsize=9)
        ax.set_xlabel("time since the stimulus began [h]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("hydrate remaining [-]")
    axes[0].legend(fontsize=8)
    mr.save(fig, os.path.join(dest, "followup_hydrate.png"))


if __name__ == "__main__":
    main()
