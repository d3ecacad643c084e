#!/usr/bin/env python3
"""Paired rate differences of the rate study (analysis/rate/run.sh): for each rate, the mean
over samples of (value at that rate - value at the reference rate on the same sample), in %,
with its standard error, and the plain means. Writes rate.csv and prints a Markdown table.

    python3 analysis/rate/summarise.py runs/rate [--reference 10] [--plot rate.png]

--against OTHER pairs each run with the same sample's run in another study folder instead
(e.g. the same rates on another grid: SET= of run.sh), at --against-rate R or the same rate.
"""
import argparse
import csv
import json
import math
import os
import re
import sys

KEYS = [("peak_q_Pa", "peak q"), ("max_excess_pore_pressure_Pa", "max excess u"),
        ("axial_strain_at_peak", "strain at peak"), ("residual_q_Pa", "residual q")]


def mean_se(xs):
    n = len(xs)
    if n == 0:
        return math.nan, math.nan
    m = sum(xs) / n
    if n < 2:
        return m, math.nan
    var = sum((x - m) ** 2 for x in xs) / (n - 1)
    return m, math.sqrt(var / n)


def completed_runs(folder):
    """(seed, rate string, run folder, summary) of each completed seed<N>_rate<R> run, in name order."""
    for name in sorted(os.listdir(folder)):
        m = re.fullmatch(r"seed(\d+)_rate([0-9.]+)", name)
        if not m:
            continue
        d = os.path.join(folder, name)
        p = os.path.join(d, "summary.json")
        if not os.path.exists(p):
            continue
        s = json.load(open(p))
        if s.get("status") != "completed":
            print(f"skipped {name}: status {s.get('status')}", file=sys.stderr)
            continue
        yield int(m.group(1)), m.group(2), d, s


def load_runs(folder):
    """{(seed, rate string): summary} of the completed seed<N>_rate<R> runs of a study folder."""
    runs = {(seed, rate): s for seed, rate, _, s in completed_runs(folder)}
    if not runs:
        sys.exit(f"{folder}: no completed seed<N>_rate<R> runs")
    return runs


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folder")
    ap.add_argument("--reference", default=None, help="reference rate in %%/s (default: the fastest below 30 %%/s, else the fastest)")
    ap.add_argument("--plot", default=None, help="PNG with the paired differences and their standard errors")
    ap.add_argument("--against", default=None, help="pair with the same samples' runs in this study folder")
    ap.add_argument("--against-rate", default=None, help="with --against: that folder's rate in %%/s (default: the same rate)")
    a = ap.parse_args()
    runs = load_runs(a.folder)
    rates = sorted({r for _, r in runs}, key=float)
    if a.against:
        other = load_runs(a.against)
        ref = a.against_rate
        label = f"{a.against} at {ref} %/s" if ref else f"{a.against} at the same rate"
    else:
        other = runs
        ref = a.reference
        if ref is None:
            below = [r for r in rates if float(r) < 30]
            ref = (below or rates)[-1]
        if ref not in rates:
            sys.exit(f"reference rate {ref} %/s not among the runs' rates {rates}")
        label = f"{ref} %/s"
    rows = []
    for r in rates:
        seeds = sorted(s for s, rr in runs if rr == r)
        rr_ref = ref if ref else r
        paired = [s for s in seeds if (s, rr_ref) in other]
        row = {"strain_rate_pct_s": float(r), "samples": len(seeds), "paired_samples": len(paired)}
        for k, _ in KEYS:
            vals = [runs[(s, r)].get(k, math.nan) for s in seeds]
            row[k + "_mean"], row[k + "_se"] = mean_se(vals)
            d = [100.0 * (runs[(s, r)].get(k, math.nan) - other[(s, rr_ref)].get(k, math.nan)) / other[(s, rr_ref)].get(k, math.nan)
                 for s in paired]
            row[k + "_paired_diff_pct"], row[k + "_paired_diff_se_pct"] = mean_se(d)
        row["wall_time_s_mean"] = mean_se([runs[(s, r)]["wall_time_s"] for s in seeds])[0]
        rows.append(row)
    out = os.path.join(a.folder, "rate.csv")
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    print(f"Paired differences against {label} (the same sample in both), mean ± standard error:\n")
    resid = any(math.isfinite(row["residual_q_Pa_mean"]) for row in rows)
    print("| rate [%/s] | samples | peak q [MPa] | Δ peak q [%] | max u [MPa] | Δ max u [%] |"
          + (" residual q [MPa] | Δ residual q [%] |" if resid else "") + " wall [s] |")
    print("|---|---|---|---|---|---|---|" + ("---|---|" if resid else ""))
    for row in rows:
        def f(k, scale=1e-6):
            return f"{row[k + '_mean'] * scale:.4f} ± {row[k + '_se'] * scale:.4f}"

        def d(k):
            if not a.against and float(row["strain_rate_pct_s"]) == float(ref):
                return "ref"
            return f"{row[k + '_paired_diff_pct']:+.2f} ± {row[k + '_paired_diff_se_pct']:.2f}"
        extra = f"{f('residual_q_Pa')} | {d('residual_q_Pa')} | " if resid else ""
        print(f"| {row['strain_rate_pct_s']:g} | {row['samples']} | {f('peak_q_Pa')} | {d('peak_q_Pa')} | "
              f"{f('max_excess_pore_pressure_Pa')} | {d('max_excess_pore_pressure_Pa')} | {extra}{row['wall_time_s_mean']:.0f} |")
    print(f"\n(written {out})")
    if a.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 4))
        x = [row["strain_rate_pct_s"] for row in rows]
        for k, label in KEYS[:2]:
            ax.errorbar(x, [row[k + "_paired_diff_pct"] for row in rows],
                        yerr=[2 * (row[k + "_paired_diff_se_pct"] if row[k + "_paired_diff_se_pct"] == row[k + "_paired_diff_se_pct"] else 0) for row in rows],
                        marker="o", capsize=3, label=label)
        ax.axhline(0, color="k", lw=0.5)
        ax.set_xscale("log")
        ax.set_xlabel("axial strain rate [%/s]")
        ax.set_ylabel(f"paired difference to {label} [%] (±2 SE)")
        ax.legend()
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(a.plot, dpi=120)
        print(a.plot)


if __name__ == "__main__":
    main()
