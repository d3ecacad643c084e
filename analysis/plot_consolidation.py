#!/usr/bin/env python3
"""Terzaghi one-dimensional consolidation (manuscript Figs. 6-7): isochrones u/p0 vs z/H at
several T_v (simulation and theory) and the degree of consolidation U vs T_v. The theory is
the run's own: its time series carries Terzaghi's u per cell (u_terzaghi_cellNN_Pa) and U.

    python3 analysis/plot_consolidation.py runs/consol [-o consolidation.png]
"""
import argparse
import os

import mhbs_run as mr


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", help="run folder written by `mhbs run configs/consolidation_1d.toml`")
    ap.add_argument("-o", "--output", help="PNG file to write")
    ap.add_argument("--tv", default="0.05,0.1,0.2,0.5,1.0", help="T_v values of the isochrones")
    args = ap.parse_args()
    run = mr.Run(args.run, scene="consolidation_1d")
    ts = run.csv("timeseries.csv", ["T_v", "U_sim", "U_settlement", "U_theory"], "a consolidation time series")
    plt = mr.pyplot()
    H, p0, top = run.summary["column_height_m"], run.summary["surcharge_Pa"], run.summary["grid_height_m"]
    ucols = sorted(k for k in ts if k.startswith("u_excess_cell"))
    tcols = sorted(k for k in ts if k.startswith("u_terzaghi_cell"))
    if len(tcols) != len(ucols):
        mr.fail(f"{run.path('timeseries.csv')} has no Terzaghi columns u_terzaghi_cellNN_Pa (written by an older mhbs?)")
    dy = top / len(ucols)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5))
    for tv in [float(x) for x in args.tv.split(",")]:
        i = min(range(len(ts["T_v"])), key=lambda k: abs(ts["T_v"][k] - tv))
        z, u, th = [], [], []
        for j, (c, t) in enumerate(zip(ucols, tcols)):
            yc = (j + 0.5) * dy
            if yc > H:
                continue
            z.append((H - yc) / H)
            u.append(ts[c][i] / p0)
            th.append(ts[t][i] / p0)
        line, = a1.plot(u, z, "o", ms=3, label=f"sim T_v = {ts['T_v'][i]:.2f}")
        a1.plot(th, z, "-", color=line.get_color(), lw=1)
    a1.invert_yaxis()
    a1.set_xlabel("excess pore pressure u / p0 (lines: Terzaghi)")
    a1.set_ylabel("depth z / H (from the drained top)")
    a1.legend(fontsize=7)
    a1.grid(alpha=0.3)
    tv = [max(t, 1e-4) for t in ts["T_v"]]
    a2.semilogx(tv, ts["U_sim"], ".", ms=3, label="simulation (pore pressure)")
    a2.semilogx(tv, ts["U_settlement"], ".", ms=2, label="simulation (settlement)")
    a2.semilogx(tv, ts["U_theory"], "k-", lw=1, label="Terzaghi")
    if "U_theory_settlement" in ts and ts["U_theory_settlement"] != ts["U_theory"]:  # a ramped load
        a2.semilogx(tv, ts["U_theory_settlement"], "k:", lw=1, label="Terzaghi (settlement, ramped load)")
    if "U_column" in ts:  # the layered column's own solution (k and m_v per row)
        a2.semilogx(tv, ts["U_column"], "k--", lw=1, label="the column's own layers (pore pressure)")
    a2.set_xlabel("time factor T_v")
    a2.set_ylabel("degree of consolidation U")
    a2.set_ylim(-0.1, 1.2)
    a2.legend(fontsize=7)
    a2.grid(alpha=0.3)
    col = run.summary.get("max_abs_error_U_column")
    fig.suptitle(f"1D consolidation: C_v = {run.get('cv_m2_s'):.3g} m^2/s, "
                 f"max |U - U_Terzaghi| = {run.get('max_abs_error_U'):.3f}"
                 + (f", against its own layers {col:.3f}" if col is not None else ""))
    mr.save(fig, args.output or run.path("consolidation.png"))


if __name__ == "__main__":
    main()
