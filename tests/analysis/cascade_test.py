#!/usr/bin/env python3
"""analysis/reconcile/cascade.py's registered verdict, on planted summaries: paired differences
inside the bands at both sigma_3' give "converged"; a consistent +5 % on the peak q at one sigma_3'
gives "biased"; a scatter whose interval crosses both 0 and the band gives "not resolved at n";
one sigma_3' only, or one sample, gives "incomplete"; an unfinished case is not paired.
usage: cascade_test.py <source dir> <work dir>"""
import json
import os
import shutil
import sys

src, work = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(src, "analysis", "reconcile"))
sys.path.insert(0, os.path.join(src, "analysis"))
import cascade  # noqa: E402


def plant(folder, rel_q, rel_u, sigmas=(1, 3), status="completed"):
    """rel_q[k], rel_u[k]: the every-step case's relative difference on sample k+1."""
    shutil.rmtree(folder, ignore_errors=True)
    for sig in sigmas:
        for k, (dq, du) in enumerate(zip(rel_q, rel_u), start=1):
            base = {"peak_q_Pa": 1e6 * sig, "max_excess_pore_pressure_Pa": 0.9e6 * sig}
            for v, (fq, fu) in {"auto": (1, 1), "every_step": (1 + dq, 1 + du)}.items():
                d = os.path.join(folder, "cases", f"T268_{sig}MPa_s{k}_{v}")
                os.makedirs(d)
                s = {"status": status if v == "every_step" and k == len(rel_q) else "completed",
                     "peak_q_Pa": base["peak_q_Pa"] * fq, "max_excess_pore_pressure_Pa": base["max_excess_pore_pressure_Pa"] * fu}
                json.dump(s, open(os.path.join(d, "summary.json"), "w"))
    return folder


def verdict(*a, **k):
    return cascade.check(plant(os.path.join(work, "planted"), *a, **k))[1]


os.makedirs(work, exist_ok=True)
assert verdict([0.001, -0.002, 0.0015], [0.001, 0.002, -0.001]) == "converged"
assert verdict([0.05, 0.052, 0.049], [0.0, 0.001, -0.001]) == "biased"
assert verdict([0.05, -0.03, 0.01], [0.0, 0.001, -0.001]) == "not resolved at n = 3"
assert verdict([0.001, -0.002, 0.0015], [0.001, 0.002, -0.001], sigmas=(1,)) == "incomplete"
assert verdict([0.001], [0.001]) == "incomplete"
# the third sample's every-step case still running: two pairs, so n = 2 (t95 = 12.7)
rows, v = cascade.check(plant(os.path.join(work, "planted"), [0.001, -0.001, 0.5], [0.0, 0.0, 0.5], status="running"))
assert rows[0][1] == "1, 2" and v == "converged", (rows, v)
# a mean +0.5 % with SE 0.05 % at n = 3 is both inside the band and resolved: converged wins (the rule's order)
assert verdict([0.0045, 0.005, 0.0055], [0.0, 0.001, -0.001]) == "converged"
print("cascade_test: ok")
