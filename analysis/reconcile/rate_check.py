#!/usr/bin/env python3
"""The rate check of a CU setting (analysis/rate/run.sh folders): for each pair of rates, the
paired relative difference (slow - fast)/fast of peak q and of the maximum excess pore pressure
per sample, its mean, standard error and 95 % interval (t-quantile for n samples), and whether
the interval lies inside the bands (peak q +-2 %, max u +-3 %: "rate-converged").

    python3 analysis/reconcile/rate_check.py runs/reconcile/rate/membrane_1MPa [...] [--markdown FILE]
"""
import argparse
import json
import math
import os
import re
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import findings as fd  # noqa: E402
import mhbs_run as mr  # noqa: E402

BANDS = {"peak_q_Pa": 0.02, "max_excess_pore_pressure_Pa": 0.03}


def paired_interval(d, lim):
    """Of paired relative differences d: (cell text, inside +-lim at 95 %, interval excludes 0); the
    interval is mean +- t95(n) SE, and one difference gives '–'."""
    m, se, n = fd.mean_se(d)
    t = fd.t95(n)
    lo, hi = m - t * se, m + t * se
    text = f"{100 * m:+.2f} ± {100 * se:.2f} [{100 * lo:+.2f}, {100 * hi:+.2f}]" if n > 1 else "–"
    return text, bool(math.isfinite(lo) and -lim <= lo and hi <= lim), bool(math.isfinite(lo) and (lo > 0 or hi < 0))


def runs(folder):
    out = {}
    for name in os.listdir(folder):
        m = re.fullmatch(r"seed(\d+)_rate([0-9.]+)", name)
        p = os.path.join(folder, name, "summary.json")
        if m and os.path.exists(p):
            s = json.load(open(p))
            if s.get("status") == "completed":
                out[(int(m.group(1)), m.group(2))] = s
    return out


def check(folder):
    r = runs(folder)
    rates = sorted({k[1] for k in r}, key=float, reverse=True)
    rows = []
    for fast, slow in zip(rates, rates[1:]):
        seeds = sorted(s for s, q in r if q == slow and (s, fast) in r)
        row = [mr.portable(folder), f"{slow} vs {fast} %/s", str(len(seeds))]
        ok = True
        for key, lim in BANDS.items():
            d = [(r[(s, slow)][key] - r[(s, fast)][key]) / abs(r[(s, fast)][key]) for s in seeds]
            text, inside, _ = paired_interval(d, lim)
            ok &= inside
            row.append(text)
        row.append("converged" if ok and len(seeds) > 1 else "not shown")
        rows.append(row)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--markdown", metavar="FILE")
    a = ap.parse_args()
    rows = [row for f in a.folders for row in check(f)]
    table = mr.md_table(["folder", "rates", "samples", "Δ peak q [%] mean ± SE [95 % interval]",
                         "Δ max u [%] mean ± SE [95 % interval]", "peak q within 2 %, max u within 3 % at 95 %"], rows)
    print(table)
    if a.markdown:
        open(a.markdown, "w").write(table)


if __name__ == "__main__":
    main()
