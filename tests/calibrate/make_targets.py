#!/usr/bin/env python3
"""Write a synthetic calibration file from a finished campaign at known parameters: every
case mean of the chosen quantities becomes a target, its uncertainty the campaign's standard
error over its samples (at least FLOOR of the value).
usage: make_targets.py <truth campaign folder> <header toml> <out toml> [held-out condition ...]"""
import csv
import sys

FLOOR = 0.02  # a 2-sample standard error can be near zero by chance
QUANTITIES = ["peak_q_Pa", "residual_q_Pa", "max_excess_pore_pressure_Pa"]

truth, header, out = sys.argv[1:4]
held = set(sys.argv[4:])
rows = list(csv.DictReader(open(f"{truth}/case_means.csv")))
lines = [open(header).read().rstrip("\n"), ""]
for r in rows:
    p_mpa = float(r["confining_pressure_eff_Pa"]) * 1e-6
    for q in QUANTITIES:
        v, se = float(r[q]), float(r[q + "_se"] or 0)
        u = max(se, FLOOR * abs(v))
        lines += [f"[targets.{r['condition']}_{p_mpa:g}MPa_{q}]",
                  f'condition = "{r["condition"]}"', f'confining_pressure = "{p_mpa:g} MPa"',
                  f'quantity = "{q}"', f"value = {v!r}", f"uncertainty = {u!r}", ""]
open(out, "w").write("\n".join(lines))
