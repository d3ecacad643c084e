#!/usr/bin/env python3
"""Broken MH bonds of a biaxial run at chosen axial strains ([M] Fig. 11): every bond broken
up to that strain, at the place it broke, coloured as [M] does: black for tension, red for
compression (a shear/rolling failure by the sign of its normal force, bonds_broken.csv's
mode_manuscript). --three-way colours mhbs's own modes instead (tension, crushing, shear).
A through-going band of broken bonds is the shear band. Also prints a band index: the share
of broken bonds within one tenth of the sample width of the best diagonal line (about 0.2
for no band).

    python3 analysis/plot_bonds.py runs/cu_ref [--strains 0.01 0.05 0.12] [--three-way] [-o bonds.png]
"""
import argparse
import math
import os

import mhbs_run as mr

COLORS = {"compression": "red", "tension": "black", "shear": "tab:blue"}
MODES = {1: "tension", 2: "compression", 3: "shear"}   # bonds_broken.csv mode codes
MANUSCRIPT = {1: "tension", 2: "compression"}         # mode_manuscript codes ([M] Fig. 11)


def band_index(pts, width, height):
    """Share of points within width/10 of the best of the two diagonal families of lines."""
    if not pts:
        return 0.0, None
    best = (0.0, None)
    for ang in [math.radians(a) for a in range(30, 151, 2)]:
        nx, ny = -math.sin(ang), math.cos(ang)
        d = sorted(nx * x + ny * y for x, y in pts)
        half = width / 10
        j = 0
        for i in range(len(d)):
            while d[i] - d[j] > 2 * half:
                j += 1
            share = (i - j + 1) / len(d)
            if share > best[0]:
                best = (share, math.degrees(ang))
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", help="biaxial run folder with bonds_broken.csv")
    ap.add_argument("--strains", nargs="+", type=float, default=[0.01, 0.05, 0.12], help="axial strains (fractions)")
    ap.add_argument("--three-way", action="store_true", help="colour by mhbs's three failure modes")
    ap.add_argument("-o", "--output", help="PNG (default <run>/bonds_broken.png)")
    args = ap.parse_args()
    mr.Run(args.run, scene="biaxial")
    col = "mode" if args.three_way else "mode_manuscript"
    names = MODES if args.three_way else MANUSCRIPT
    c = mr.read_csv(os.path.join(args.run, "bonds_broken.csv"), ["axial_strain", "x_m", "y_m", col], "a bonds_broken.csv")
    rows = [{"axial_strain": e, "x_m": x, "y_m": y, "mode": names.get(int(m), str(m))}
            for e, x, y, m in zip(c["axial_strain"], c["x_m"], c["y_m"], c[col])]
    plt = mr.pyplot()
    xs = [float(r["x_m"]) for r in rows] or [0.0]
    ys = [float(r["y_m"]) for r in rows] or [0.0]
    W, H = max(xs) - min(xs), max(ys) - min(ys)
    fig, ax = plt.subplots(1, len(args.strains), figsize=(3.2 * len(args.strains), 6), squeeze=False)
    for a, eps in zip(ax[0], args.strains):
        sel = [r for r in rows if float(r["axial_strain"]) <= eps]
        for mode, colour in COLORS.items():
            m = [r for r in sel if r["mode"] == mode]
            if m or mode in names.values():
                a.scatter([r["x_m"] for r in m], [r["y_m"] for r in m], s=2, c=colour, label=f"{mode} ({len(m)})")
        share, ang = band_index([(float(r["x_m"]), float(r["y_m"])) for r in sel], W, H)
        a.set_title(f"ε_a ≤ {100 * eps:g} %: {len(sel)} broken\nband index {share:.2f}", fontsize=9)
        a.set_aspect("equal")
        a.set_xlim(min(xs), max(xs))
        a.set_ylim(min(ys), max(ys))
        a.legend(fontsize=6, loc="lower right")
        print(f"axial strain <= {eps:g}: {len(sel)} broken bonds, band index {share:.2f}"
              + (f" along {ang:.0f} deg" if ang is not None else ""))
    mr.save(fig, args.output or os.path.join(args.run, "bonds_broken.png"))


if __name__ == "__main__":
    main()
