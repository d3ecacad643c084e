#!/usr/bin/env python3
"""A variant campaign beside its base campaign, case by case on the same samples.

A switch variant (e.g. configs/campaign_table1_bonds_after.toml) reruns some of a programme's
conditions with one setting changed and the programme's seeds, so each variant case pairs with
the base case of the same condition, sigma_3' and sample seed (campaign.json's sample_seeds).
For each (condition, sigma_3') the paired difference variant - base, mean +- standard error over
the common samples (design.md §9), of peak q, max excess u and residual q (relative, %) and of
Skempton's A at the peak (absolute); per condition the sigma_3' trend of peak q (lowest to highest
sigma_3', relative) in both and its paired change; and the Mohr-Coulomb envelopes of both (the
per-sample fits of fits.json, or, where the two ran different sigma_3' for a condition, both
refitted per sample on the sigma_3' they share) with their paired differences. "differs" means |mean| >= t95(n) SE (the two-sided 95 % t-quantile for n samples).

    python3 analysis/compare_campaigns.py runs/table1 runs/table1_bonds_after [--markdown FILE] [--csv FILE]
"""
import argparse
import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import findings as fd
import mhbs_run as mr  # noqa: E402
from mhbs_run import fail, md_table  # noqa: E402

QUANTITIES = [  # (fits.json peak key, column label, relative?)
    ("peak_q_Pa", "peak q", True),
    ("max_excess_pore_pressure_Pa", "max u", True),
    ("residual_q_Pa", "residual q", True),
    ("skempton_A_at_peak", "A at peak", False),
]


def read_campaign(folder):
    """(fits.json, {sample index: pairing key}): the key is the sample's seed (campaign.json's
    sample_seeds, or fits.json's in a published folder such as docs/table1 that has no
    campaign.json), or for a one-sample campaign the path of its sample checkpoint, so two
    campaigns on the same prepared sample pair too."""
    paths = [os.path.join(folder, n) for n in ("fits.json", "campaign.json")]
    if not os.path.exists(paths[0]):
        fail(f"{paths[0]} not found: not a fitted campaign folder (run `mhbs fit {folder}`)")
    with open(paths[0]) as f:
        fits = json.load(f)
    published = not os.path.exists(paths[1])
    if published and not fits.get("sample_seeds"):
        fail(f"{paths[1]} not found and {paths[0]} has no sample_seeds: not a campaign folder "
             f"(nor a published one) whose samples can be paired")
    if published:
        cj = fits
    else:
        with open(paths[1]) as f:
            cj = json.load(f)
    seeds = cj.get("sample_seeds")
    if seeds:
        return fits, {k + 1: f"seed {s}" for k, s in enumerate(seeds)}
    ck = cj.get("sample_checkpoint")
    if not ck:
        fail(f"{paths[1]} has neither sample_seeds nor sample_checkpoint: cannot pair its samples")
    return fits, {1: "checkpoint " + os.path.realpath(ck)}


def peaks_by_seed(fits, seeds):
    """{(condition, sigma_3' [Pa]): {pairing key: peak record}}."""
    out = {}
    for p in fits.get("peaks", []):
        s = seeds.get(p.get("sample", 1))
        if s is None:
            fail(f"fits.json names sample {p.get('sample')} of case {p.get('case', '?')}, which campaign.json does not list")
        out.setdefault((p["condition"], round(p["confining_pressure_eff_Pa"])), {})[s] = p
    return out


def paired(a, b, key, relative):
    """{seed: b - a} (relative to |a|, in %, when `relative`) over the seeds both have."""
    d = {}
    for s in sorted(set(a) & set(b)):
        x, y = a[s].get(key), b[s].get(key)
        if x is None or y is None or not (math.isfinite(x) and math.isfinite(y)) or (relative and x == 0):
            continue
        d[s] = 100.0 * (y - x) / abs(x) if relative else y - x
    return d


def verdict(m, se, n):
    if not (math.isfinite(m) and math.isfinite(se)) or n < 2:
        return "no SE"
    return "differs" if se > 0 and abs(m) >= fd.t95(n) * se else "within t95 SE"


def pm(m, se, nd=2):
    if not math.isfinite(m):
        return "–"
    return f"{m:+.{nd}f} ± {se:.{nd}f}" if math.isfinite(se) else f"{m:+.{nd}f}"


def case_rows(base, var):
    """One row per (condition, sigma_3') both campaigns ran on a common seed; means over those seeds."""
    rows = []
    for key in sorted(set(base) & set(var)):
        a, b = base[key], var[key]
        common = sorted(set(a) & set(b))
        if not common:
            continue
        row = {"condition": key[0], "confining_pressure_eff_MPa": key[1] / 1e6, "samples": len(common),
               "base_peak_q_MPa": fd.mean_se([a[s]["peak_q_Pa"] / 1e6 for s in common])[0],
               "variant_peak_q_MPa": fd.mean_se([b[s]["peak_q_Pa"] / 1e6 for s in common])[0]}
        for k, label, rel in QUANTITIES:
            m, se, _ = fd.mean_se(paired(a, b, k, rel))
            row[label] = (m, se)
        rows.append(row)
    return rows


def trend_rows(base, var):
    """Per condition: peak q at the highest sigma_3' over the lowest, -1 (%), per seed, in both."""
    rows = []
    for cond in sorted({k[0] for k in var}):
        s3 = sorted(k[1] for k in var if k[0] == cond and (cond, k[1]) in base)
        if len(s3) < 2:
            continue
        lo, hi = (cond, s3[0]), (cond, s3[-1])
        tb = paired(base[lo], base[hi], "peak_q_Pa", True)
        tv = paired(var[lo], var[hi], "peak_q_Pa", True)
        common = sorted(set(tb) & set(tv))
        rows.append({"condition": cond, "from_MPa": s3[0] / 1e6, "to_MPa": s3[-1] / 1e6,
                     "base": fd.mean_se([tb[s] for s in common]), "variant": fd.mean_se([tv[s] for s in common]),
                     "change": fd.mean_se([tv[s] - tb[s] for s in common])})
    return rows


P_OF = {"effective": "p_eff_at_peak_Pa", "total": "p_total_at_peak_minus_back_pressure_Pa"}


def refit(peaks, cond, s3s, kind):
    """{pairing key: (phi_deg, c_Pa)}: per sample, the least-squares line q = p sin(phi) + c cos(phi)
    through the peaks at the σ3' in s3s only (p' or p minus the back pressure), so that two
    campaigns that ran different σ3' are compared on the same points."""
    out = {}
    keys = set.intersection(*(set(peaks[(cond, s3)]) for s3 in s3s))
    for k in keys:
        pts = [(peaks[(cond, s3)][k].get(P_OF[kind]), peaks[(cond, s3)][k].get("peak_q_Pa")) for s3 in s3s]
        if any(p is None or q is None for p, q in pts):
            continue
        n, sp, sq = len(pts), sum(p for p, _ in pts), sum(q for _, q in pts)
        spp, spq = sum(p * p for p, _ in pts), sum(p * q for p, q in pts)
        den = n * spp - sp * sp
        if den == 0:
            continue
        b = (n * spq - sp * sq) / den
        if abs(b) >= 1:
            continue
        phi = math.asin(b)
        out[k] = (math.degrees(phi), (sq - b * sp) / n / math.cos(phi))
    return out


def envelope_rows(fb, sb, fv, sv, conditions, base, var):
    """Per condition and kind: (phi, c) of both as mean +- SE over samples and the paired change.
    Where the two ran different σ3' for a condition, both are refitted on the σ3' they share."""
    rows = []
    for cond in conditions:
        s3b, s3v = sorted(s for c, s in base if c == cond), sorted(s for c, s in var if c == cond)
        shared = sorted(set(s3b) & set(s3v))
        for kind in ("effective", "total"):
            label = cond
            if s3b == s3v:
                eb = {sb[k]: v for k, v in fd.envelope_per_sample(fb, cond, kind).items() if k in sb}
                ev = {sv[k]: v for k, v in fd.envelope_per_sample(fv, cond, kind).items() if k in sv}
            elif len(shared) >= 2:
                eb, ev = refit(base, cond, shared, kind), refit(var, cond, shared, kind)
                label = f"{cond} (both on σ3' = {', '.join(f'{s / 1e6:g}' for s in shared)} MPa)"
            else:
                continue
            common = sorted(set(eb) & set(ev))
            if not common:
                continue
            row = {"condition": label, "kind": kind, "samples": len(common)}
            for i, name, scale in ((0, "phi_deg", 1.0), (1, "c_MPa", 1e-6)):
                row["base_" + name] = fd.mean_se([eb[s][i] * scale for s in common])
                row["variant_" + name] = fd.mean_se([ev[s][i] * scale for s in common])
                row["change_" + name] = fd.mean_se([(ev[s][i] - eb[s][i]) * scale for s in common])
            rows.append(row)
    return rows


def tables(cases, trends, envs):
    """[(title, headers, rows)] of the comparison, cells as text (report.py renders them)."""
    out = [("Paired differences variant − base per case, mean ± SE over the samples both ran",
            ["condition", "σ3' [MPa]", "samples", "peak q base → variant [MPa]", "Δ peak q [%]", "Δ max u [%]",
             "Δ residual q [%]", "Δ A at peak", "peak q"],
            [[r["condition"], f"{r['confining_pressure_eff_MPa']:g}", str(r["samples"]),
              f"{r['base_peak_q_MPa']:.3f} → {r['variant_peak_q_MPa']:.3f}", pm(*r["peak q"]), pm(*r["max u"]),
              pm(*r["residual q"]), pm(*r["A at peak"], nd=3), verdict(*r["peak q"], r["samples"])] for r in cases])]
    if trends:
        out.append(("Peak q from the lowest to the highest σ3' (relative, per sample)",
                    ["condition", "σ3' [MPa]", "samples", "base [%]", "variant [%]", "change [points]", "change"],
                    [[t["condition"], f"{t['from_MPa']:g} → {t['to_MPa']:g}", str(t["change"][2]),
                      pm(*t["base"][:2], nd=1), pm(*t["variant"][:2], nd=1), pm(*t["change"][:2], nd=1),
                      verdict(*t["change"])] for t in trends]))
    if envs:
        def v(e, k, nd):
            m, se, _ = e[k]
            return f"{m:.{nd}f} ± {se:.{nd}f}" if math.isfinite(se) else f"{m:.{nd}f}"
        out.append(("Mohr–Coulomb envelopes (2D invariants, per-sample fits, mean ± SE)",
                    ["condition", "envelope", "samples", "φ base [°]", "φ variant [°]", "Δφ [°]", "c base [MPa]",
                     "c variant [MPa]", "Δc [MPa]"],
                    [[e["condition"], e["kind"], str(e["samples"]), v(e, "base_phi_deg", 1), v(e, "variant_phi_deg", 1),
                      pm(*e["change_phi_deg"][:2], nd=1), v(e, "base_c_MPa", 2), v(e, "variant_c_MPa", 2),
                      pm(*e["change_c_MPa"][:2], nd=2)] for e in envs]))
    return out


def compare(base_dir, var_dir):
    """The comparison's tables and per-case rows of a variant folder against its base folder."""
    fb, sb = read_campaign(base_dir)
    fv, sv = read_campaign(var_dir)
    base, var = peaks_by_seed(fb, sb), peaks_by_seed(fv, sv)
    cases = case_rows(base, var)
    if not cases:
        fail(f"{var_dir} and {base_dir} share no finished case (condition, σ3' and sample)")
    conds = sorted({r["condition"] for r in cases})
    return tables(cases, trend_rows(base, var), envelope_rows(fb, sb, fv, sv, conds, base, var)), cases


def markdown(base_dir, var_dir, tabs):
    out = [f"Variant `{mr.portable(var_dir)}` against base `{mr.portable(base_dir)}`: paired differences variant − base, "
           "mean ± standard error over the samples both ran (same seeds); *differs* = |mean| ≥ t95 SE (95 % t-quantile for the samples both ran).", ""]
    for title, headers, rows in tabs:
        out += [f"{title}:", "", md_table(headers, rows)]
    return "\n".join(out)


def write_csv(path, cases):
    cols = ["condition", "confining_pressure_eff_MPa", "samples", "base_peak_q_MPa", "variant_peak_q_MPa"]
    names = {"peak q": "d_peak_q_pct", "max u": "d_max_u_pct", "residual q": "d_residual_q_pct",
             "A at peak": "d_skempton_A_at_peak"}
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols + [x for n in names.values() for x in (n, n + "_se")])
        for r in cases:
            w.writerow([r[c] for c in cols] + [x for n in names for x in r[n]])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("base", help="the programme's campaign folder")
    ap.add_argument("variant", help="the variant's campaign folder (same seeds, a subset of the conditions)")
    ap.add_argument("--markdown", metavar="FILE", help="also write the tables to FILE")
    ap.add_argument("--csv", metavar="FILE", help="per-case paired differences as CSV")
    a = ap.parse_args()
    tabs, cases = compare(a.base, a.variant)
    text = markdown(a.base, a.variant, tabs)
    print(text, end="")
    if a.markdown:
        with open(a.markdown, "w") as f:
            f.write(text)
    if a.csv:
        write_csv(a.csv, cases)


if __name__ == "__main__":
    main()
