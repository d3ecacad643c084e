#!/usr/bin/env python3
"""Settling of a single grain (manuscript Fig. 4): v(t) and drag(t) against the drag-law
terminal velocity.

    python3 analysis/plot_settling.py runs/settling [more runs ...] [-o settling.png]

Reads each run's timeseries.csv and summary.json; writes a PNG (default: <first run>/settling.png).
"""
import argparse
import os

import mhbs_run as mr


def load(run):
    r = mr.Run(run, scene="settling")
    cols = r.csv("timeseries.csv", ["t_s", "v_y_m_s", "fluid_u_y_m_s", "drag_y_N", "weight_N", "pressure_force_y_N",
                                    "terminal_velocity_analytic_m_s"], "a settling time series")
    return cols, r.summary


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="run folders written by `mhbs run configs/settling.toml`")
    ap.add_argument("-o", "--output", help="PNG file to write")
    args = ap.parse_args()
    plt = mr.pyplot()

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for run in args.runs:
        c, s = load(run)
        label = os.path.basename(os.path.normpath(run))
        t = c["t_s"]
        ax1.plot(t, [-v for v in c["v_y_m_s"]], label=f"{label}: grain")
        ax1.plot(t, [u - v for u, v in zip(c["fluid_u_y_m_s"], c["v_y_m_s"])], "--", lw=0.8,
                 label=f"{label}: slip (grain - fluid)")
        ax2.plot(t, c["drag_y_N"], label=f"{label}: drag")
        ax2.plot(t, [w - p for w, p in zip(c["weight_N"], c["pressure_force_y_N"])], ":",
                 label=f"{label}: weight - buoyancy")
    vt = c["terminal_velocity_analytic_m_s"][0]
    ax1.axhline(vt, color="k", lw=0.8, label=f"drag-law terminal velocity {vt:.4f} m/s")
    ax1.set_xlabel("time t [s]")
    ax1.set_ylabel("settling velocity [m/s]")
    ax1.legend(fontsize=8)
    ax1.grid(alpha=0.3)
    ax2.set_xlabel("time t [s]")
    ax2.set_ylabel("vertical force on the grain [N]")
    ax2.legend(fontsize=8)
    ax2.grid(alpha=0.3)
    if s:
        fig.suptitle(f"Single-grain settling: v_t = {s.get('terminal_velocity_m_s', float('nan')):.5f} m/s, "
                     f"error {100 * s.get('terminal_velocity_rel_error', float('nan')):+.2f}% "
                     f"(slip {100 * s.get('terminal_slip_rel_error', float('nan')):+.2f}%)")
    mr.save(fig, args.output or os.path.join(args.runs[0], "settling.png"))


if __name__ == "__main__":
    main()
