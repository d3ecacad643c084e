#!/usr/bin/env python3
"""Terzaghi one-dimensional consolidation (manuscript Figs. 6-7): isochrones u/p0 vs z/H at
several T_v (simulation and theory) and the degree of consolidation U vs T_v.

    python3 analysis/plot_consolidation.py runs/consol [-o consolidation.png]
"""
import argparse
import csv
import json
import math
import os
import sys


def terzaghi_u(zH, tv, terms=200):
    s = 0.0
    for m in range(terms):
        M = (2 * m + 1) * math.pi / 2
        s += 2 / M * math.sin(M * zH) * math.exp(-M * M * tv)
    return s


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", help="run folder written by `mhbs run configs/consolidation_1d.toml`")
    ap.add_argument("-o", "--output", help="PNG file to write")
    ap.add_argument("--tv", default="0.05,0.1,0.2,0.5,1.0", help="T_v values of the isochrones")
    args = ap.parse_args()
    ts = os.path.join(args.run, "timeseries.csv")
    sm = os.path.join(args.run, "summary.json")
    if not os.path.exists(ts) or not os.path.exists(sm):
        sys.exit(f"error: {ts} or {sm} not found (is {args.run} a consolidation_1d run folder?)")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        sys.exit("error: matplotlib is missing; install Debian's python3-matplotlib and run with /usr/bin/python3")
    with open(sm) as f:
        s = json.load(f)
    with open(ts, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or "T_v" not in rows[0]:
        sys.exit(f"error: {ts} has no T_v column: not a consolidation time series")
    H, p0 = s["column_height_m"], s["surcharge_Pa"]
    ucols = [k for k in rows[0] if k.startswith("u_excess_cell")]
    ny = len(ucols)
    height = H + (ny and 0)
    # Cell centres from the grid spanning the column plus its clear-water margin.
    top = s.get("grid_height_m", H)
    dy = top / ny
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5))
    tvs = [float(x) for x in args.tv.split(",")]
    for tv in tvs:
        row = min(rows, key=lambda r: abs(float(r["T_v"]) - tv))
        z, u = [], []
        for j, c in enumerate(ucols):
            yc = (j + 0.5) * dy
            if yc > H:
                continue
            z.append((H - yc) / H)
            u.append(float(row[c]) / p0)
        line, = a1.plot(u, z, "o", ms=3, label=f"sim T_v = {float(row['T_v']):.2f}")
        zz = [k / 100 for k in range(101)]
        a1.plot([terzaghi_u(q, tv) for q in zz], zz, "-", color=line.get_color(), lw=1)
    a1.invert_yaxis()
    a1.set_xlabel("excess pore pressure u / p0")
    a1.set_ylabel("depth z / H (from the drained top)")
    a1.legend(fontsize=7)
    a1.grid(alpha=0.3)
    tv = [float(r["T_v"]) for r in rows]
    a2.semilogx([max(t, 1e-4) for t in tv], [float(r["U_sim"]) for r in rows], ".", ms=3, label="simulation (pore pressure)")
    a2.semilogx([max(t, 1e-4) for t in tv], [float(r["U_settlement"]) for r in rows], ".", ms=2, label="simulation (settlement)")
    a2.semilogx([max(t, 1e-4) for t in tv], [float(r["U_theory"]) for r in rows], "k-", lw=1, label="Terzaghi")
    a2.set_xlabel("time factor T_v")
    a2.set_ylabel("degree of consolidation U")
    a2.set_ylim(-0.1, 1.2)
    a2.legend(fontsize=7)
    a2.grid(alpha=0.3)
    fig.suptitle(f"1D consolidation: C_v = {s['cv_m2_s']:.3g} m^2/s, max |U - U_Terzaghi| = {s['max_abs_error_U']:.3f}")
    fig.tight_layout()
    out = args.output or os.path.join(args.run, "consolidation.png")
    fig.savefig(out, dpi=120)
    print(out)


if __name__ == "__main__":
    main()
