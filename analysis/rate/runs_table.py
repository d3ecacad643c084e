#!/usr/bin/env python3
"""Every completed run of one or more study folders (analysis/rate/run.sh) as one CSV row:
the folder's label, seed, rate, the headline values, and from the time series the effective
lateral stress and the intact bonds at peak q and at the start of the shear (what the
consolidation left). Prints the table as Markdown too.

    python3 analysis/rate/runs_table.py LABEL=FOLDER [LABEL=FOLDER ...] -o runs.csv
"""
import argparse
import csv
import os
import sys

from summarise import completed_runs

HEAD = ["peak_q_Pa", "axial_strain_at_peak", "max_excess_pore_pressure_Pa", "residual_q_Pa", "skempton_A_at_peak",
        "wall_time_s"]


def run_row(label, seed, rate, d, s):
    row = {"variant": label, "seed": seed, "strain_rate_pct_s": float(rate),
           "pressure_transfer": s.get("pressure_transfer", "")}
    for k in HEAD:
        row[k] = s.get(k, "")
    ts = os.path.join(d, "timeseries.csv")
    rows = list(csv.DictReader(open(ts))) if os.path.exists(ts) else []
    if rows:
        q = [float(r["q_Pa"]) for r in rows]
        peak = rows[q.index(max(q))]
        row["sigma3_eff_at_peak_Pa"] = float(peak["sigma3_eff_Pa"])
        row["bonds_intact_at_start"] = int(float(rows[0]["bonds_intact"]))
        row["bonds_intact_at_peak"] = int(float(peak["bonds_intact"]))
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", nargs="+", help="LABEL=FOLDER")
    ap.add_argument("-o", "--output", required=True, help="CSV to write")
    a = ap.parse_args()
    out = []
    for spec in a.folders:
        if "=" not in spec:
            sys.exit(f"{spec}: expected LABEL=FOLDER")
        label, folder = spec.split("=", 1)
        if not os.path.isdir(folder):
            sys.exit(f"{folder}: no such folder")
        out += [run_row(label, *run) for run in completed_runs(folder)]
    if not out:
        sys.exit("no completed runs")
    cols = []
    for r in out:
        cols += [k for k in r if k not in cols]
    with open(a.output, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        w.writerows(out)
    print("| variant | seed | rate [%/s] | peak q [MPa] | ε_a at peak | max u [MPa] | residual q [MPa] | σ3' at peak [MPa] | bonds intact: start / peak |")
    print("|---|---|---|---|---|---|---|---|---|")
    mpa = lambda v: f"{v / 1e6:.4f}" if isinstance(v, (int, float)) else "–"
    for r in out:
        print(f"| {r['variant']} | {r['seed']} | {r['strain_rate_pct_s']:g} | {mpa(r['peak_q_Pa'])} | "
              f"{r['axial_strain_at_peak']:.4f} | {mpa(r['max_excess_pore_pressure_Pa'])} | {mpa(r['residual_q_Pa'])} | "
              f"{mpa(r.get('sigma3_eff_at_peak_Pa'))} | {r.get('bonds_intact_at_start', '–')} / {r.get('bonds_intact_at_peak', '–')} |")
    print(f"\n(written {a.output})")


if __name__ == "__main__":
    main()
