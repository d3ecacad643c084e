#!/usr/bin/env python3
"""Consolidated-undrained biaxial tests (manuscript Fig. 10): (a) q vs axial strain,
(b) excess pore pressure vs axial strain, (c) total and effective stress paths (q vs p, p').
Any number of runs; q = (s1 - s3)/2, p = (s1 + s3)/2 (2D invariants of the manuscript).

    python3 analysis/plot_cu.py runs/cu_ref runs/cu_clean [-o cu.png]
"""
import argparse
import os

import mhbs_run as mr


def load(run):
    r = mr.Run(run, scene="biaxial")
    cols = r.csv("timeseries.csv", ["axial_strain", "q_Pa", "p_Pa", "p_eff_Pa", "u_excess_mean_Pa"], "a biaxial time series")
    c = r.summary.get("conditions", {})
    label = r.name + f" (S_Hb {100 * c.get('S_Hb', 0):.0f} %, sigma3' {c.get('confining_pressure_eff_Pa', 0) / 1e6:.1f} MPa)"
    return cols, label


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="run folders of `mhbs run configs/cu_*.toml`")
    ap.add_argument("-o", "--output", help="PNG file to write (default <first run>/cu.png)")
    args = ap.parse_args()
    plt = mr.pyplot()
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    for run in args.runs:
        c, label = load(run)
        ea = [100 * e for e in c["axial_strain"]]
        q = [v / 1e6 for v in c["q_Pa"]]
        line, = ax[0].plot(ea, q, label=label)
        ax[1].plot(ea, [v / 1e6 for v in c["u_excess_mean_Pa"]], color=line.get_color(), label=label)
        ax[2].plot([v / 1e6 for v in c["p_Pa"]], q, "--", color=line.get_color(), lw=0.8)
        ax[2].plot([v / 1e6 for v in c["p_eff_Pa"]], q, "-", color=line.get_color(), label=label)
    ax[0].set_xlabel("axial strain [%]")
    ax[0].set_ylabel("q = (s1 - s3)/2 [MPa]")
    ax[0].set_title("(a) deviator stress")
    ax[1].set_xlabel("axial strain [%]")
    ax[1].set_ylabel("excess pore pressure [MPa]")
    ax[1].set_title("(b) pore pressure")
    ax[2].set_xlabel("p (dashed: total), p' (solid: effective) [MPa]")
    ax[2].set_ylabel("q [MPa]")
    ax[2].set_title("(c) stress paths")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    mr.save(fig, args.output or os.path.join(args.runs[0], "cu.png"))


if __name__ == "__main__":
    main()
