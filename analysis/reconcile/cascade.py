#!/usr/bin/env python3
"""The registered check of docs/studies/reconcile/cascade.md: per sigma_3', the paired relative
difference (every DEM step - automatic interval) / automatic of the peak q and of the maximum
excess pore pressure, mean +- SE and the 95 % interval (t-quantile for n samples), and the verdict
under the registered rule: "converged" (both inside +-2 % / +-3 % at both sigma_3'), "biased" (a
mean beyond t95(n) SE from 0), otherwise "not resolved at n".

    python3 analysis/reconcile/cascade.py runs/cascade_study [--markdown FILE]
"""
import argparse
import json
import math
import os
import re
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import mhbs_run as mr  # noqa: E402
from rate_check import BANDS, paired_interval  # noqa: E402
CASE = re.compile(r"T268_(\d)MPa_s(\d+)_(auto|every_step)")


def cases(folder):
    out = {}
    root = os.path.join(folder, "cases")
    for name in sorted(os.listdir(root)):
        m = CASE.fullmatch(name)
        p = os.path.join(root, name, "summary.json")
        if m and os.path.exists(p):
            s = json.load(open(p))
            if s.get("status") == "completed":
                out[(int(m.group(1)), int(m.group(2)), m.group(3))] = s
    return out


def check(folder):
    c = cases(folder)
    rows, inside_all, biased, n_min = [], True, False, math.inf
    for sig in sorted({k[0] for k in c}):
        seeds = sorted(k for s, k, v in c if s == sig and v == "auto" and (sig, k, "every_step") in c)
        n_min = min(n_min, len(seeds))
        row = [f"{sig} MPa", ", ".join(map(str, seeds))]
        for key, lim in BANDS.items():
            d = [(c[(sig, k, "every_step")][key] - c[(sig, k, "auto")][key]) / abs(c[(sig, k, "auto")][key]) for k in seeds]
            text, inside, excludes_0 = paired_interval(d, lim)
            inside_all &= inside
            biased |= excludes_0
            row.append(" ".join(f"{100 * x:+.2f}" for x in d))
            row.append(text)
        rows.append(row)
    if len(rows) < 2 or n_min < 2:
        verdict = "incomplete"
    elif inside_all:
        verdict = "converged"
    elif biased:
        verdict = "biased"
    else:
        verdict = f"not resolved at n = {n_min}"
    return rows, verdict


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folder")
    ap.add_argument("--markdown", metavar="FILE")
    a = ap.parse_args()
    rows, verdict = check(a.folder)
    table = mr.md_table(["σ3'", "samples", "Δ peak q by sample [%]", "Δ peak q [%] mean ± SE [95 % interval]",
                         "Δ max u by sample [%]", "Δ max u [%] mean ± SE [95 % interval]"], rows)
    text = table + f"\nVerdict (registered rule): **{verdict}**\n"
    print(text)
    if a.markdown:
        open(a.markdown, "w").write(text)


if __name__ == "__main__":
    main()
