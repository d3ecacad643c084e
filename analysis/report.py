#!/usr/bin/env python3
"""Report of a CU test campaign (manuscript §6): figures and a self-contained report.html.

Reads <campaign>/manifest.json, fits.json (written by `mhbs campaign` / `mhbs fit`) and the
finished cases' timeseries.csv. Figures (PNG, also embedded in the HTML):
  series_<name>.png   q and excess pore pressure vs axial strain per series ([M] Figs. 12, 13, 15)
  peak_vs_SHb.png     peak q vs S_Hb with the Santamarina-Ruppel fit ([M] Fig. 16)
  phi_c_vs_P_T.png    friction angle and cohesion vs back pressure and temperature ([M] Fig. 14)
  phi_c_vs_SHb.png    friction angle and cohesion vs S_Hb ([M] Fig. 17)
  stress_paths.png    total and effective stress paths with the envelopes ([M] Fig. 10c)

    python3 analysis/report.py runs/table1 [-o runs/table1/report.html]
"""
import argparse
import base64
import html
import json
import math
import os

import mhbs_run as mr
from mhbs_run import fail

# [M]'s numbers the report puts ours beside (manuscript §6.1-6.3, physics.md §6)
MANUSCRIPT = {
    "phi_eff_deg": {0.0: 21.1, 0.25: 17.3},
    "phi_total_deg": {0.0: 16.8, 0.25: 7.36},
    "sr": {"a": 0.18, "b": 0.08, "c": 1.15, "q_maxc_Pa": 11.45e6},
}
STYLES = {1: "-", 2: "--", 3: ":"}


def read_json(path, hint):
    if not os.path.exists(path):
        fail(f"{path} not found ({hint})")
    with open(path) as f:
        return json.load(f)


def read_series(case_dir):
    path = os.path.join(case_dir, "timeseries.csv")
    if not os.path.exists(path):
        return None
    return mr.read_csv(path, ["axial_strain", "q_Pa", "p_Pa", "p_eff_Pa", "u_excess_mean_Pa"], "a biaxial time series")


def load(campaign):
    man = read_json(os.path.join(campaign, "manifest.json"), "is this a folder of `mhbs campaign`?")
    fits = read_json(os.path.join(campaign, "fits.json"), f"run `mhbs fit {campaign}` first")
    cases = []
    for c in man.get("cases", []):
        meta = c.get("meta", {})
        rec = {"name": c["name"], "state": c.get("state", "?"), "wall_s": c.get("wall_time_s", 0.0),
               "condition": meta.get("condition", c["name"]), "series": meta.get("series", []),
               "T_K": meta.get("T_K"), "P_Pa": meta.get("back_pressure_Pa"), "S_Hb": meta.get("S_Hb"),
               "s3_Pa": meta.get("confining_pressure_eff_Pa"), "summary": None, "ts": None,
               "error": c.get("error")}
        sp = os.path.join(c.get("dir", ""), "summary.json")
        if os.path.exists(sp):
            with open(sp) as f:
                s = json.load(f)
            if s.get("status") == "completed":
                rec["summary"] = s
                rec["ts"] = read_series(c["dir"])
        cases.append(rec)
    return man, fits, cases


def finished(cases):
    return [c for c in cases if c["summary"] is not None]


def mpa(v):
    return v / 1e6


def fmt(v, nd=3):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return f"{v:.{nd}g}"


def envelope(fits, cond, kind):
    for e in fits.get("envelopes", []):
        if e.get("condition") == cond:
            x = e.get(kind, {})
            if "phi_deg" in x:
                return x
    return None


# ---------------------------------------------------------------- figures
def fig_series(plt, cases, series, out):
    cs = [c for c in finished(cases) if series in c["series"] and c["ts"]]
    if not cs:
        return None
    conds = []
    for c in cs:
        if c["condition"] not in conds:
            conds.append(c["condition"])
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for c in cs:
        col = colors[conds.index(c["condition"]) % len(colors)]
        ls = STYLES.get(round(mpa(c["s3_Pa"])), "-.")
        ea = [100 * e for e in c["ts"]["axial_strain"]]
        lab = f"{c['condition']}, σ3' {mpa(c['s3_Pa']):g} MPa"
        ax[0].plot(ea, [mpa(v) for v in c["ts"]["q_Pa"]], ls, color=col, label=lab)
        ax[1].plot(ea, [mpa(v) for v in c["ts"]["u_excess_mean_Pa"]], ls, color=col, label=lab)
    ax[0].set_ylabel("q = (σ1 − σ3)/2 [MPa]")
    ax[1].set_ylabel("mean excess pore pressure [MPa]")
    for a in ax:
        a.set_xlabel("axial strain [%]")
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=7, ncol=2)
    fig.suptitle(f"{series.replace('_', ' ')} series")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


def fig_peak_vs_sat(plt, cases, fits, out):
    sr = fits.get("santamarina_ruppel", {})
    series = sr.get("series", "saturation")
    cs = [c for c in finished(cases) if series in c["series"]]
    if not cs:
        return None
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    groups = sorted({round(mpa(c["s3_Pa"]), 3) for c in cs})
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, g in enumerate(groups):
        gc = sorted([c for c in cs if round(mpa(c["s3_Pa"]), 3) == g], key=lambda c: c["S_Hb"])
        col = colors[k % len(colors)]
        ax.plot([100 * c["S_Hb"] for c in gc], [mpa(c["summary"]["peak_q_Pa"]) for c in gc], "o", color=col,
                label=f"σ3' = {g:g} MPa")
        if "a" in sr:
            es = [c["summary"].get("void_ratio_consolidated", float("nan")) for c in gc]
            e = sum(es) / len(es)
            n = e / (1 + e) if sr.get("normaliser_n") == "porosity" else e
            xs = [i / 100 for i in range(0, 56)]
            ys = [sr["a"] * g + sr["b"] * mpa(sr["q_maxc_Pa"]) * ((s / n) ** sr["c"] if s > 0 else 0) for s in xs]
            ax.plot([100 * s for s in xs], ys, "-", color=col, lw=1)
    if "a" in sr:
        ax.set_title(f"Santamarina–Ruppel: a = {sr['a']:.3g}, b = {sr['b']:.3g}, c = {sr['c']:.3g}", fontsize=10)
    ax.set_xlabel("S_Hb [%]")
    ax.set_ylabel("peak q [MPa]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


def envelope_rows(fits, cases, series, key):
    rows = []
    for e in fits.get("envelopes", []):
        if series not in e.get("series", []):
            continue
        ef, tt = e.get("effective", {}), e.get("total", {})
        if "phi_deg" not in ef:
            continue
        rows.append((e[key], ef, tt))
    return sorted(rows, key=lambda r: r[0])


def plot_phi_c(ax_phi, ax_c, rows, scale, xlabel):
    xs = [scale(r[0]) for r in rows]
    for kind, idx, mk in (("φ' / c' (effective)", 1, "o-"), ("φ / c (total)", 2, "s--")):
        ph = [r[idx].get("phi_deg", float("nan")) for r in rows]
        se = [r[idx].get("se_phi_deg") or 0 for r in rows]
        ax_phi.errorbar(xs, ph, yerr=[s if s == s else 0 for s in se], fmt=mk, capsize=3, label=kind)
        c = [mpa(r[idx].get("c_Pa", float("nan"))) for r in rows]
        sc = [mpa(r[idx].get("se_c_Pa") or 0) for r in rows]
        ax_c.errorbar(xs, c, yerr=[s if s == s else 0 for s in sc], fmt=mk, capsize=3, label=kind)
    ax_phi.set_ylabel("friction angle [deg]")
    ax_c.set_ylabel("cohesion [MPa]")
    for a in (ax_phi, ax_c):
        a.set_xlabel(xlabel)
        a.grid(alpha=0.3)
        a.legend(fontsize=7)


def fig_phi_c_PT(plt, fits, cases, out):
    rp = envelope_rows(fits, cases, "back_pressure", "back_pressure_Pa")
    rt = envelope_rows(fits, cases, "temperature", "T_K")
    if not rp and not rt:
        return None
    fig, ax = plt.subplots(2, 2, figsize=(11, 7))
    if rp:
        plot_phi_c(ax[0][0], ax[1][0], rp, mpa, "back pressure [MPa]")
    if rt:
        plot_phi_c(ax[0][1], ax[1][1], rt, lambda t: t, "temperature [K]")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


def fig_phi_c_sat(plt, fits, cases, out):
    rs = envelope_rows(fits, cases, fits.get("santamarina_ruppel", {}).get("series", "saturation"), "S_Hb")
    if not rs:
        return None
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    plot_phi_c(ax[0], ax[1], rs, lambda s: 100 * s, "S_Hb [%]")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


def reference_condition(cases):
    conds = [c["condition"] for c in finished(cases)]
    for pref in ("T268", "reference"):
        if pref in conds:
            return pref
    bonded = [c["condition"] for c in finished(cases) if (c["S_Hb"] or 0) > 0]
    return bonded[0] if bonded else (conds[0] if conds else None)


def fig_paths(plt, fits, cases, out):
    ref = reference_condition(cases)
    cs = [c for c in finished(cases) if c["condition"] == ref and c["ts"]]
    if not cs:
        return None, ref
    fig, ax = plt.subplots(figsize=(7, 5))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    pmax = 0
    for k, c in enumerate(sorted(cs, key=lambda c: c["s3_Pa"])):
        col = colors[k % len(colors)]
        ts = c["ts"]
        P = c["P_Pa"] or 0
        ax.plot([mpa(v - P) for v in ts["p_Pa"]], [mpa(v) for v in ts["q_Pa"]], "--", color=col, lw=0.9)
        ax.plot([mpa(v) for v in ts["p_eff_Pa"]], [mpa(v) for v in ts["q_Pa"]], "-", color=col,
                label=f"σ3' = {mpa(c['s3_Pa']):g} MPa")
        pmax = max(pmax, max(mpa(v - P) for v in ts["p_Pa"]), max(mpa(v) for v in ts["p_eff_Pa"]))
    for kind, ls in (("effective", "-"), ("total", "--")):
        e = envelope(fits, ref, kind)
        if e:
            phi = math.radians(e["phi_deg"])
            xs = [0, pmax * 1.05]
            ax.plot(xs, [x * math.sin(phi) + mpa(e["c_Pa"]) * math.cos(phi) for x in xs], ls, color="k", lw=1.5,
                    label=f"{kind} envelope: φ = {e['phi_deg']:.1f}°, c = {mpa(e['c_Pa']):.2f} MPa")
    ax.set_xlabel("p − back pressure (dashed: total), p' (solid: effective) [MPa]")
    ax.set_ylabel("q [MPa]")
    ax.set_title(f"stress paths, condition {ref}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out, ref


# ---------------------------------------------------------------- findings
def by_cond(cases):
    d = {}
    for c in finished(cases):
        d.setdefault(c["condition"], []).append(c)
    for v in d.values():
        v.sort(key=lambda c: c["s3_Pa"])
    return d


def monotone(values, increasing=True):
    pairs = list(zip(values, values[1:]))
    return all((b > a) if increasing else (b < a) for a, b in pairs) if pairs else None


def findings(cases, fits):
    """Each of [M]'s qualitative findings, checked against our data: (text, verdict, evidence)."""
    out = []
    bc = by_cond(cases)
    ref = reference_condition(cases)

    def add(text, ok, evidence):
        out.append((text, "insufficient data" if ok is None else ("reproduced" if ok else "not reproduced"), evidence))

    rc = bc.get(ref, [])
    if rc:
        eps = [100 * c["summary"]["axial_strain_at_peak"] for c in rc]
        soft = [c["summary"]["residual_q_Pa"] < 0.85 * c["summary"]["peak_q_Pa"] for c in rc]
        add(f"§6.1 strain softening with the peak q near 1 % axial strain ({ref})",
            all(soft) and all(0.3 <= e <= 2.0 for e in eps),
            "peak at " + ", ".join(f"{e:.2f} %" for e in eps) + "; residual/peak " +
            ", ".join(f"{c['summary']['residual_q_Pa'] / c['summary']['peak_q_Pa']:.2f}" for c in rc))
        eu = [100 * c["summary"]["axial_strain_at_max_excess_pore_pressure"] for c in rc]
        dec = []
        for c in rc:
            u = c["ts"]["u_excess_mean_Pa"] if c["ts"] else None
            dec.append(u is not None and u[-1] < 0.8 * max(u))
        add("§6.1 excess pore pressure rises to about 0.75–1 % axial strain, then declines",
            all(0.5 <= e <= 1.5 for e in eu) and all(dec),
            "maximum at " + ", ".join(f"{e:.2f} %" for e in eu) + "; declines afterwards: " +
            ", ".join("yes" if d else "no" for d in dec))
    inc_q, inc_u, n = 0, 0, 0
    for cond, cs in bc.items():
        if len(cs) < 2:
            continue
        n += 1
        inc_q += bool(monotone([c["summary"]["peak_q_Pa"] for c in cs]))
        inc_u += bool(monotone([c["summary"]["max_excess_pore_pressure_Pa"] for c in cs]))
    add("§6.1 peak q increases with σ3'", (inc_q == n) if n else None, f"{inc_q} of {n} conditions")
    add("§6.1 maximum excess pore pressure increases with σ3'", (inc_u == n) if n else None, f"{inc_u} of {n} conditions")
    clean = bc.get("clean", [])
    bonded = [c for c in finished(cases) if (c["S_Hb"] or 0) > 0 and c["T_K"] == (clean[0]["T_K"] if clean else None)
              and c["P_Pa"] == (clean[0]["P_Pa"] if clean else None)]
    if clean and bonded:
        rel = []
        for c in bonded:
            cl = [k for k in clean if k["s3_Pa"] == c["s3_Pa"]]
            if cl:
                rel.append(c["summary"]["residual_q_Pa"] / cl[0]["summary"]["residual_q_Pa"] - 1)
        add("§6.1 the bonded sample's residual q is close to the clean sand's (within 15 %)",
            all(abs(r) < 0.15 for r in rel) if rel else None,
            "bonded/clean − 1: " + ", ".join(f"{100 * r:+.0f} %" for r in rel))
    else:
        add("§6.1 the bonded sample's residual q is close to the clean sand's", None, "needs the clean condition")

    def series_trend(series, key, label, increasing, what="peak_q_Pa"):
        conds = sorted({c["condition"] for c in finished(cases) if series in c["series"]},
                       key=lambda k: bc[k][0][key])
        if len(conds) < 2:
            return None, "fewer than 2 conditions"
        ok, parts = True, []
        for s3 in sorted({c["s3_Pa"] for k in conds for c in bc[k]}):
            vals = []
            for k in conds:
                m = [c for c in bc[k] if c["s3_Pa"] == s3]
                if m:
                    vals.append(m[0]["summary"][what])
            if len(vals) == len(conds):
                mono = monotone(vals, increasing)
                ok &= bool(mono)
                parts.append(f"σ3' {mpa(s3):g} MPa: " + " → ".join(f"{mpa(v):.3g}" for v in vals))
        return ok, "; ".join(parts) + f" MPa ({label})"

    ok, ev = series_trend("temperature", "T_K", "T rising", False)
    add("§6.2 lower temperature → higher peak strength", ok, ev)

    def spread(series, what="max_excess_pore_pressure_Pa"):
        conds = {c["condition"] for c in finished(cases) if series in c["series"]}
        worst = None
        for s3 in sorted({c["s3_Pa"] for c in finished(cases) if c["condition"] in conds}):
            v = [c["summary"][what] for c in finished(cases) if c["condition"] in conds and c["s3_Pa"] == s3]
            if len(v) >= 2:
                sp = (max(v) - min(v)) / (sum(v) / len(v))
                worst = sp if worst is None else max(worst, sp)
        return worst

    sp = spread("temperature")
    add("§6.2 temperature has a small impact on the maximum excess pore pressure (spread < 15 %)",
        None if sp is None else sp < 0.15, "largest spread " + (f"{100 * sp:.0f} %" if sp is not None else "–"))
    ok, ev = series_trend("back_pressure", "P_Pa", "back pressure rising", True)
    add("§6.2 higher back pressure → higher peak strength", ok, ev)
    sp = spread("back_pressure")
    add("§6.2 pore-pressure histories of similar magnitude across back pressures (spread < 15 %)",
        None if sp is None else sp < 0.15, "largest spread " + (f"{100 * sp:.0f} %" if sp is not None else "–"))
    for series, key, label, inc in (("back_pressure", "back_pressure_Pa", "back pressure", True),
                                    ("temperature", "T_K", "falling temperature", False)):
        rows = envelope_rows(fits, cases, series, key)
        if len(rows) >= 2:
            phis = [r[2]["phi_deg"] for r in rows if "phi_deg" in r[2]]
            cs = [r[2]["c_Pa"] for r in rows if "c_Pa" in r[2]]
            ok = bool(monotone(phis, inc)) and bool(monotone(cs, inc))
            ev = "total φ " + " → ".join(f"{p:.1f}°" for p in phis) + "; c " + " → ".join(f"{mpa(c):.2f}" for c in cs) + " MPa"
        else:
            ok, ev = None, "fewer than 2 envelopes"
        add(f"§6.2 φ and c increase with {label}", ok, ev)
    ok, ev = series_trend("saturation", "S_Hb", "S_Hb rising", True)
    add("§6.3 peak strength enhanced by S_Hb", ok, ev)
    ok, ev = series_trend("saturation", "S_Hb", "S_Hb rising", True, "max_excess_pore_pressure_Pa")
    add("§6.3 maximum excess pore pressure enhanced by S_Hb", ok, ev)
    rows = envelope_rows(fits, cases, "saturation", "S_Hb")
    r0 = [r for r in rows if r[0] == 0]
    r25 = [r for r in rows if abs(r[0] - 0.25) < 1e-9]
    if r0 and r25:
        ok = r25[0][1]["phi_deg"] < r0[0][1]["phi_deg"] and r25[0][2]["phi_deg"] < r0[0][2]["phi_deg"]
        ev = (f"φ'/φ {r0[0][1]['phi_deg']:.1f}°/{r0[0][2]['phi_deg']:.1f}° at 0 % → "
              f"{r25[0][1]['phi_deg']:.1f}°/{r25[0][2]['phi_deg']:.1f}° at 25 % ([M]: 21.1°/16.8° → 17.3°/7.36°)")
    else:
        ok, ev = None, "needs envelopes at S_Hb = 0 and 25 %"
    add("§6.3 φ' and φ fall from S_Hb = 0 to 25 %", ok, ev)
    hi = [r for r in rows if r[0] >= 0.25]
    if len(hi) >= 2:
        ok = hi[-1][1]["phi_deg"] > hi[0][1]["phi_deg"]
        ev = f"φ' {hi[0][1]['phi_deg']:.1f}° at {100 * hi[0][0]:.0f} % → {hi[-1][1]['phi_deg']:.1f}° at {100 * hi[-1][0]:.0f} % ([M]: about 23°)"
    else:
        ok, ev = None, "needs envelopes at 2 saturations ≥ 25 %"
    add("§6.3 φ' rises again from S_Hb = 25 to 50 %", ok, ev)
    if len(rows) >= 2:
        cs = [r[2]["c_Pa"] for r in rows]
        ok = bool(monotone(cs)) and 0.75e6 <= cs[-1] <= 3e6
        ev = "total c " + " → ".join(f"{mpa(c):.2f}" for c in cs) + " MPa ([M]: 0 → about 1.5 MPa)"
    else:
        ok, ev = None, "fewer than 2 envelopes"
    add("§6.3 cohesion rises with S_Hb from 0 to about 1.5 MPa", ok, ev)
    sr = fits.get("santamarina_ruppel", {})
    if "c" in sr:
        ok = abs(sr["c"] - 1.15) <= max(2 * (sr.get("se_c") or 0), 0.25)
        ev = f"c = {sr['c']:.3g} ± {fmt(sr.get('se_c'), 2)} ([M]: 1.15; Santamarina–Ruppel's THF tests: 2)"
    else:
        ok, ev = None, sr.get("error", "not fitted")
    add("§6.3 the saturation exponent of eq. 30 is near 1.15 (weaker than the THF tests' 2)", ok, ev)
    return out


# ---------------------------------------------------------------- html
def img_tag(path, caption):
    with open(path, "rb") as f:
        data = base64.b64encode(f.read()).decode("ascii")
    return (f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")


def table(headers, rows):
    h = "".join(f"<th>{html.escape(x)}</th>" for x in headers)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>"


def build_html(campaign, man, fits, cases, figs, found):
    e = html.escape
    parts = [f"<h1>CU test campaign: {e(os.path.basename(os.path.normpath(campaign)))}</h1>",
             f"<p>Campaign file <code>{e(str(man.get('source', '')))}</code>; {man.get('counts', {}).get('done', 0)} of "
             f"{len(cases)} cases finished, {man.get('counts', {}).get('failed', 0)} failed. Stresses are 2D invariants "
             "p = (σ1+σ3)/2, q = (σ1−σ3)/2; total stresses are relative to the back pressure.</p>"]
    rows = []
    for c in cases:
        s = c["summary"] or {}
        rows.append([e(c["name"]), e(c["condition"]), fmt(c["T_K"]), fmt(mpa(c["P_Pa"] or 0)), fmt(100 * (c["S_Hb"] or 0)),
                     fmt(mpa(c["s3_Pa"] or 0)), e(c["state"]) + (f" ({e(c['error'])})" if c.get("error") else ""),
                     fmt(mpa(s["peak_q_Pa"])) if s else "–",
                     fmt(100 * s["axial_strain_at_peak"]) if s else "–",
                     fmt(mpa(s["max_excess_pore_pressure_Pa"])) if s else "–",
                     fmt(mpa(s["residual_q_Pa"])) if s else "–", f"{c['wall_s'] / 60:.1f}"])
    parts.append("<h2>Conditions and results</h2>")
    parts.append(table(["case", "condition", "T [K]", "back pressure [MPa]", "S_Hb [%]", "σ3' [MPa]", "state",
                        "peak q [MPa]", "ε_a at peak [%]", "max excess u [MPa]", "residual q [MPa]", "wall [min]"], rows))
    parts.append("<h2>Strength parameters beside the manuscript's</h2>")
    rows = []
    for env in fits.get("envelopes", []):
        ef, tt = env.get("effective", {}), env.get("total", {})
        S = env.get("S_Hb")
        mphe = MANUSCRIPT["phi_eff_deg"].get(S)
        mpht = MANUSCRIPT["phi_total_deg"].get(S)
        rows.append([e(env["condition"]), fmt(100 * S), str(env.get("points", "")),
                     f"{fmt(ef.get('phi_deg'))} ± {fmt(ef.get('se_phi_deg'), 2)}", fmt(mphe),
                     f"{fmt(mpa(ef['c_Pa']) if 'c_Pa' in ef else None)} ± {fmt(mpa(ef['se_c_Pa']) if ef.get('se_c_Pa') is not None else None, 2)}",
                     f"{fmt(tt.get('phi_deg'))} ± {fmt(tt.get('se_phi_deg'), 2)}", fmt(mpht),
                     f"{fmt(mpa(tt['c_Pa']) if 'c_Pa' in tt else None)} ± {fmt(mpa(tt['se_c_Pa']) if tt.get('se_c_Pa') is not None else None, 2)}"])
    parts.append(table(["condition", "S_Hb [%]", "points", "φ' [deg]", "[M] φ'", "c' [MPa]", "φ [deg]", "[M] φ", "c [MPa]"], rows))
    sr = fits.get("santamarina_ruppel", {})
    if "a" in sr:
        parts.append(f"<p>Santamarina–Ruppel (eq. 30), σ_peak = a σ3' + b q_max,c (S_Hb/n)^c over the "
                     f"'{e(sr.get('series', ''))}' series, {sr.get('points')} points, n = {e(sr.get('normaliser_n', ''))}, "
                     f"ours with q_max,c = {fmt(mpa(sr['q_maxc_Pa']), 4)} MPa from {e(sr.get('q_maxc_source', ''))}; "
                     f"[M]'s with 11.45 MPa ({e(sr.get('manuscript', {}).get('q_maxc_source', 'physics.md §2'))}). "
                     f"The data identify only the product b·q_max,c, so that is what is compared.</p>")
        bq = sr.get("b_q_maxc_Pa", sr["b"] * sr["q_maxc_Pa"])
        sbq = sr.get("se_b_q_maxc_Pa", (sr.get("se_b") or math.nan) * sr["q_maxc_Pa"])
        parts.append(table(["", "a", "b·q_max,c [MPa]", "c", "q_max,c used [MPa]", "b", "R²"],
                           [["ours", f"{fmt(sr['a'])} ± {fmt(sr['se_a'], 2)}", f"{fmt(mpa(bq))} ± {fmt(mpa(sbq), 2)}",
                             f"{fmt(sr['c'])} ± {fmt(sr['se_c'], 2)}", fmt(mpa(sr['q_maxc_Pa']), 4),
                             f"{fmt(sr['b'])} ± {fmt(sr['se_b'], 2)}", fmt(sr.get("r2"))],
                            ["[M]", "0.18", fmt(0.08 * 11.45), "1.15", "11.45", "0.08", "–"]]))
    else:
        parts.append(f"<p>Santamarina–Ruppel fit: not fitted ({e(sr.get('error', 'no data'))}).</p>")
    parts.append("<h2>The manuscript's findings, checked against these data</h2>")
    parts.append(table(["finding", "verdict", "evidence"],
                       [[e(t), f'<span class="{v.replace(" ", "-")}">{e(v)}</span>', e(ev)] for t, v, ev in found]))
    parts.append("<h2>Figures</h2>")
    parts.extend(img_tag(p, cap) for p, cap in figs)
    style = ("body{font-family:sans-serif;max-width:1200px;margin:2em auto;color:#222}"
             "table{border-collapse:collapse;margin:1em 0;font-size:13px}td,th{border:1px solid #bbb;padding:3px 7px}"
             "th{background:#eee}img{max-width:100%}figure{margin:1.5em 0}figcaption{font-size:13px;color:#555}"
             ".reproduced{color:#070;font-weight:bold}.not-reproduced{color:#a00;font-weight:bold}"
             ".insufficient-data{color:#888}")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>mhbs campaign report</title>"
            f"<style>{style}</style></head><body>\n" + "\n".join(parts) + "\n</body></html>\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("campaign", help="campaign folder of `mhbs campaign`")
    ap.add_argument("-o", "--output", help="HTML file (default <campaign>/report.html)")
    args = ap.parse_args()
    plt = mr.pyplot()
    man, fits, cases = load(args.campaign)
    if not finished(cases):
        fail(f"{args.campaign}: no finished cases to report")
    fdir = os.path.join(args.campaign, "figures")
    os.makedirs(fdir, exist_ok=True)
    figs = []
    for series, cap in (("temperature", "temperature series ([M] Fig. 12)"),
                        ("back_pressure", "back-pressure series ([M] Fig. 13)"),
                        ("saturation", "saturation series ([M] Fig. 15)")):
        p = fig_series(plt, cases, series, os.path.join(fdir, f"series_{series}.png"))
        if p:
            figs.append((p, f"q and mean excess pore pressure vs axial strain, {cap}; line style = σ3' (1 solid, 2 dashed, 3 dotted MPa)"))
    p = fig_peak_vs_sat(plt, cases, fits, os.path.join(fdir, "peak_vs_SHb.png"))
    if p:
        figs.append((p, "peak q vs S_Hb with the Santamarina–Ruppel fit ([M] Fig. 16)"))
    p = fig_phi_c_PT(plt, fits, cases, os.path.join(fdir, "phi_c_vs_P_T.png"))
    if p:
        figs.append((p, "friction angle and cohesion vs back pressure (left) and temperature (right) ([M] Fig. 14)"))
    p = fig_phi_c_sat(plt, fits, cases, os.path.join(fdir, "phi_c_vs_SHb.png"))
    if p:
        figs.append((p, "friction angle and cohesion vs S_Hb ([M] Fig. 17)"))
    p, ref = fig_paths(plt, fits, cases, os.path.join(fdir, "stress_paths.png"))
    if p:
        figs.append((p, f"total (dashed) and effective (solid) stress paths of condition {ref} with the envelopes ([M] Fig. 10c)"))
    found = findings(cases, fits)
    out = args.output or os.path.join(args.campaign, "report.html")
    with open(out, "w") as f:
        f.write(build_html(args.campaign, man, fits, cases, figs, found))
    print(out)
    for t, v, ev in found:
        print(f"  [{v}] {t}: {ev}")


if __name__ == "__main__":
    main()
