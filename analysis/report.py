#!/usr/bin/env python3
"""Report of a CU test campaign (manuscript §6): figures and a self-contained report.html.

Reads <campaign>/manifest.json, fits.json (written by `mhbs campaign` / `mhbs fit`) and the
finished cases' timeseries.csv. Figures (PNG, also embedded in the HTML):
  series_<name>.png   q and excess pore pressure vs axial strain per series ([M] Figs. 12, 13, 15)
  peak_vs_SHb.png     peak q vs S_Hb with the Santamarina-Ruppel fit ([M] Fig. 16)
  phi_c_vs_P_T.png    friction angle and cohesion vs back pressure and temperature ([M] Fig. 14)
  phi_c_vs_SHb.png    friction angle and cohesion vs S_Hb ([M] Fig. 17)
  stress_paths.png    total and effective stress paths with the envelopes ([M] Fig. 10c)

    python3 analysis/report.py runs/table1 [-o runs/table1/report.html] [--variant runs/table1_bonds_after]
    python3 analysis/report.py docs/table1 --splice-variants docs/table1/report.html --variant DIR ...

A --variant folder (a switch variant on the programme's samples) adds its paired comparison
(analysis/compare_campaigns.py) to report.html and to the Markdown tables. --splice-variants puts
the variants into an existing report.html instead (the base may then be a published folder such as
docs/table1, whose fits.json pairs by sample seed): each replaces the block of its folder name,
the others stay.
"""
import argparse
import base64
import html
import json
import math
import os

import compare_campaigns as cc
import findings as fd
import mhbs_run as mr
from mhbs_run import fail

# [M]'s numbers the report puts ours beside (manuscript §6.1-6.3, model.md §10)
MANUSCRIPT = {
    "phi_eff_deg": {0.0: 21.1, 0.25: 17.3, 0.5: 23.0},   # 50 %: "about 23°" (OCR "23 % 8", model.md §10 [U])
    "phi_total_deg": {0.0: 16.8, 0.25: 7.36, 0.5: 8.0},
    "sr": {"a": 0.18, "b": 0.08, "c": 1.15, "q_maxc_Pa": 11.45e6},
}
STYLES = {1: "-", 2: "--", 3: ":"}


def read_json(path, hint):
    if not os.path.exists(path):
        fail(f"{path} not found ({hint})")
    with open(path) as f:
        return json.load(f)


def read_series(case_dir):
    """A case's time series: timeseries.csv, or the timeseries.csv.gz a published case keeps."""
    path = os.path.join(case_dir, "timeseries.csv")
    if not os.path.exists(path):
        path += ".gz"
    if not os.path.exists(path):
        return None
    return mr.read_csv(path, ["axial_strain", "q_Pa", "p_Pa", "p_eff_Pa", "u_excess_mean_Pa"], "a biaxial time series")


def read_run(case_dir):
    """(summary, time series) of a case's completed run in case_dir; (None, None) otherwise."""
    sp = os.path.join(case_dir, "summary.json")
    if not os.path.exists(sp):
        return None, None
    with open(sp) as f:
        s = json.load(f)
    return (s, read_series(case_dir)) if s.get("status") == "completed" else (None, None)


def load(campaign):
    man = read_json(os.path.join(campaign, "manifest.json"), "is this a folder of `mhbs campaign`?")
    fits = read_json(os.path.join(campaign, "fits.json"), f"run `mhbs fit {campaign}` first")
    cases = []
    for c in man.get("cases", []):
        meta = c.get("meta", {})
        rec = {"name": c["name"], "state": c.get("state", "?"), "wall_s": c.get("wall_time_s", 0.0),
               "condition": meta.get("condition", c["name"]), "series": meta.get("series", []),
               "sample": meta.get("sample", 1),
               "T_K": meta.get("T_K"), "P_Pa": meta.get("back_pressure_Pa"), "S_Hb": meta.get("S_Hb"),
               "s3_Pa": meta.get("confining_pressure_eff_Pa"), "summary": None, "ts": None,
               "error": c.get("error")}
        rec["summary"], rec["ts"] = read_run(c.get("dir", ""))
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


PARAM_HEADERS = ["condition", "S_Hb [%]", "points", "φ' [deg]", "[M] φ'", "c' [MPa]", "φ [deg]", "[M] φ", "c [MPa]"]
SR_HEADERS = ["", "a", "b·q_max,c [MPa]", "c", "q_max,c used [MPa]", "b", "R²"]


def param_rows(fits, esc=lambda x: x):
    """Per condition: effective and total Mohr-Coulomb envelope, mean ± SE, beside [M]'s angles."""
    def pm(x, key, scale=1.0):
        v, se = x.get(key), x.get("se_" + key)
        return f"{fmt(v * scale if v is not None else None)} ± {fmt(se * scale if se is not None else None, 2)}"
    rows = []
    for env in fits.get("envelopes", []):
        ef, tt = env.get("effective", {}), env.get("total", {})
        S = env.get("S_Hb")
        rows.append([esc(env["condition"]), fmt(100 * S), str(env.get("points", "")),
                     pm(ef, "phi_deg"), fmt(MANUSCRIPT["phi_eff_deg"].get(S)), pm(ef, "c_Pa", 1e-6),
                     pm(tt, "phi_deg"), fmt(MANUSCRIPT["phi_total_deg"].get(S)), pm(tt, "c_Pa", 1e-6)])
    return rows


def sr_rows(sr):
    """Santamarina-Ruppel eq. 30: ours (mean ± SE) and [M]'s; only b·q_max,c is identified by the data."""
    bq = sr.get("b_q_maxc_Pa", sr["b"] * sr["q_maxc_Pa"])
    sbq = sr.get("se_b_q_maxc_Pa", (sr.get("se_b") or math.nan) * sr["q_maxc_Pa"])
    m = MANUSCRIPT["sr"]
    return [["ours", f"{fmt(sr['a'])} ± {fmt(sr['se_a'], 2)}", f"{fmt(mpa(bq))} ± {fmt(mpa(sbq), 2)}",
             f"{fmt(sr['c'])} ± {fmt(sr['se_c'], 2)}", fmt(mpa(sr['q_maxc_Pa']), 4),
             f"{fmt(sr['b'])} ± {fmt(sr['se_b'], 2)}", fmt(sr.get("r2"))],
            ["[M]", fmt(m["a"]), fmt(m["b"] * mpa(m["q_maxc_Pa"])), fmt(m["c"]), fmt(mpa(m["q_maxc_Pa"]), 4),
             fmt(m["b"]), "–"]]


# ---------------------------------------------------------------- figures
# error bars drawn over open markers, so a small standard error still shows
ERRORBAR = dict(ms=5, mfc="white", capsize=4, elinewidth=1.3, barsabove=True, zorder=3)


def colours(plt, n):
    """n distinct colours: the default cycle up to 10, tab20 beyond (no colour reused)."""
    if n <= 10:
        return plt.rcParams["axes.prop_cycle"].by_key()["color"][:max(n, 1)]
    cmap = plt.get_cmap("tab20")
    return [cmap(k % 20) for k in range(n)]


def ensemble_curve(cs, key):
    """The cases' (samples') curves of `key` on a common strain grid: (strain %, mean, SE or None).
    The grid spans the strain all of them reached; one case gives its own curve and no band."""
    import numpy as np
    if len(cs) == 1:
        ts = cs[0]["ts"]
        return [100 * e for e in ts["axial_strain"]], [mpa(v) for v in ts[key]], None
    top = min(max(c["ts"]["axial_strain"]) for c in cs)
    grid = np.linspace(0.0, top, 300)
    ys = np.array([np.interp(grid, c["ts"]["axial_strain"], [mpa(v) for v in c["ts"][key]]) for c in cs])
    return list(100 * grid), list(ys.mean(axis=0)), list(ys.std(axis=0, ddof=1) / math.sqrt(len(cs)))


def fig_series(plt, cases, series, out):
    # each condition and sigma_3': the mean over its samples with a +-SE band (or, with one sample,
    # that sample's curve, named in the title)
    cs = [c for c in finished(cases) if series in c["series"] and c["ts"]]
    if not cs:
        return None
    conds, groups = [], {}
    for c in cs:
        if c["condition"] not in conds:
            conds.append(c["condition"])
        groups.setdefault((c["condition"], round(mpa(c["s3_Pa"]), 3)), []).append(c)
    samples = sorted({c["sample"] for c in cs})
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    cols = colours(plt, len(conds))
    for (cond, s3), gc in sorted(groups.items(), key=lambda kv: (conds.index(kv[0][0]), kv[0][1])):
        col = cols[conds.index(cond)]
        ls = STYLES.get(round(s3), "-.")
        lab = f"{cond}, σ3' {s3:g} MPa"
        for a, key in ((ax[0], "q_Pa"), (ax[1], "u_excess_mean_Pa")):
            x, m, se = ensemble_curve(gc, key)
            a.plot(x, m, ls, color=col, label=lab, lw=1.2)
            if se is not None:
                a.fill_between(x, [v - e for v, e in zip(m, se)], [v + e for v, e in zip(m, se)], color=col, alpha=0.2, lw=0)
    ax[0].set_ylabel("q = (σ1 − σ3)/2 [MPa]")
    ax[1].set_ylabel("mean excess pore pressure [MPa]")
    for a in ax:
        a.set_xlabel("axial strain [%]")
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=7, ncol=2)
    what = (f"mean ± SE over {len(samples)} samples (band)" if len(samples) > 1
            else f"one sample (sample {samples[0]}): no spread shown")
    fig.suptitle(f"{series.replace('_', ' ')} series: {what}")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


def sr_curve(a, bq, c, s3, e, smin, smax):
    """eq. 30, q = a sigma_3' + b q_max,c (S/n)^c [MPa], over [smin, smax] of S_Hb (fractions)."""
    xs = [smin + (smax - smin) * k / 60 for k in range(61)]
    return [100 * x for x in xs], [a * s3 + bq * (x / e) ** c for x in xs]


def fig_peak_vs_sat(plt, cases, fits, out):
    sr = fits.get("santamarina_ruppel", {})
    series = sr.get("series", "saturation")
    cs = [c for c in finished(cases) if series in c["series"]]
    if not cs:
        return None
    fig, ax = plt.subplots(figsize=(7, 4.8))
    groups = sorted({round(mpa(c["s3_Pa"]), 3) for c in cs})
    cols = colours(plt, len(groups))
    man = MANUSCRIPT["sr"]
    samples = sorted({c["sample"] for c in cs})
    for k, g in enumerate(groups):
        gc = sorted([c for c in cs if round(mpa(c["s3_Pa"]), 3) == g], key=lambda c: c["S_Hb"])
        col = cols[k]
        by_s = {}
        for c in gc:
            by_s.setdefault(c["S_Hb"], []).append(mpa(c["summary"]["peak_q_Pa"]))
        xs = sorted(by_s)
        ms = [fd.mean_se(by_s[x]) for x in xs]
        ax.errorbar([100 * x for x in xs], [m[0] for m in ms], yerr=[m[1] if m[1] == m[1] else 0 for m in ms], fmt="o",
                    color=col, label=f"σ3' = {g:g} MPa: mean ± SE over {len(samples)} sample(s)", **ERRORBAR)
        # the fits over the range of the bonded data only (eq. 30 has no S_Hb = 0 limit at c < 0),
        # at this sigma_3''s mean void ratio (the normaliser), said in the legend
        bonded = [x for x in xs if x > 0]
        if not bonded:
            continue
        es = [c["summary"].get("void_ratio_consolidated", float("nan")) for c in gc if c["S_Hb"] > 0]
        e = sum(es) / len(es)
        n = e / (1 + e) if sr.get("normaliser_n") == "porosity" else e
        if "a" in sr and sr.get("r2", -1) >= 0:
            x, y = sr_curve(sr["a"], sr["b"] * mpa(sr["q_maxc_Pa"]), sr["c"], g, n, min(bonded), max(bonded))
            ax.plot(x, y, "-", color=col, lw=1.2, label="eq. 30, our fit" if k == 0 else None)
        x, y = sr_curve(man["a"], man["b"] * mpa(man["q_maxc_Pa"]), man["c"], g, n, min(bonded), max(bonded))
        ax.plot(x, y, ":", color=col, lw=1.5, label="eq. 30, [M]'s a, b q_max,c, c" if k == 0 else None)
    if "a" in sr:
        r2 = sr.get("r2", float("nan"))
        if r2 == r2 and r2 < 0:
            title = (f"eq. 30 (Santamarina–Ruppel): R² = {r2:.2f} < 0, the form does not describe these data "
                     "(no fitted curve drawn)")
        else:
            title = f"eq. 30 (Santamarina–Ruppel): a = {sr['a']:.3g}, b = {sr['b']:.3g}, c = {sr['c']:.3g}, R² = {r2:.2f}"
        ax.set_title(title + f"\n[M]: a = {man['a']}, b = {man['b']}, c = {man['c']}; curves at each σ3''s mean void ratio",
                     fontsize=8.5)
    ax.set_xlabel("S_Hb [%]")
    ax.set_ylabel("peak q [MPa]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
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


def plot_phi_c(ax_phi, ax_c, rows, scale, xlabel, manuscript=None):
    xs = [scale(r[0]) for r in rows]
    for kind, idx, mk in (("φ' / c' (effective)", 1, "o-"), ("φ / c (total)", 2, "s--")):
        ph = [r[idx].get("phi_deg", float("nan")) for r in rows]
        se = [r[idx].get("se_phi_deg") or 0 for r in rows]
        ax_phi.errorbar(xs, ph, yerr=[s if s == s else 0 for s in se], fmt=mk, label=kind + ", mean ± SE", **ERRORBAR)
        c = [mpa(r[idx].get("c_Pa", float("nan"))) for r in rows]
        sc = [mpa(r[idx].get("se_c_Pa") or 0) for r in rows]
        ax_c.errorbar(xs, c, yerr=[s if s == s else 0 for s in sc], fmt=mk, label=kind + ", mean ± SE", **ERRORBAR)
    if manuscript:  # [M]'s values where it gives them: {x: phi'} and {x: phi}
        for key, mk, lab in (("phi_eff_deg", "*", "[M] φ'"), ("phi_total_deg", "P", "[M] φ")):
            pts = sorted(manuscript.get(key, {}).items())
            ax_phi.plot([scale(x) for x, _ in pts], [v for _, v in pts], mk, color="k", ms=9, label=lab, zorder=4)
    ax_phi.set_ylabel("friction angle φ', φ [deg]")
    ax_c.set_ylabel("cohesion c', c [MPa]")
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
    plot_phi_c(ax[0], ax[1], rs, lambda s: 100 * s, "S_Hb [%]", manuscript=MANUSCRIPT)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


def reference_condition(cases):
    return fd.reference_condition(fd.Ensemble(cases))


def fig_paths(plt, fits, cases, out):
    ref = reference_condition(cases)
    cs = [c for c in finished(cases) if c["condition"] == ref and c["ts"]]
    if not cs:
        return None, ref
    fig, ax = plt.subplots(figsize=(7.5, 5.2))
    s3s = sorted({round(mpa(c["s3_Pa"]), 3) for c in cs})
    cols = colours(plt, len(s3s))
    pmax = 0
    for c in sorted(cs, key=lambda c: (c["s3_Pa"], c["sample"])):
        k = s3s.index(round(mpa(c["s3_Pa"]), 3))
        n = sum(1 for x in cs if round(mpa(x["s3_Pa"]), 3) == s3s[k])
        first = c["sample"] == min(x["sample"] for x in cs if round(mpa(x["s3_Pa"]), 3) == s3s[k])
        ts = c["ts"]
        P = c["P_Pa"] or 0
        ax.plot([mpa(v - P) for v in ts["p_Pa"]], [mpa(v) for v in ts["q_Pa"]], "--", color=cols[k], lw=0.6, alpha=0.7)
        ax.plot([mpa(v) for v in ts["p_eff_Pa"]], [mpa(v) for v in ts["q_Pa"]], "-", color=cols[k], lw=0.9,
                label=f"σ3' = {s3s[k]:g} MPa ({n} sample{'s' if n > 1 else ''})" if first else None)
        pmax = max(pmax, max(mpa(v - P) for v in ts["p_Pa"]), max(mpa(v) for v in ts["p_eff_Pa"]))
    for kind, ls, sym in (("effective", "-", ("φ'", "c'")), ("total", "--", ("φ", "c"))):
        e = envelope(fits, ref, kind)
        if e:
            phi = math.radians(e["phi_deg"])
            xs = [0, pmax * 1.05]
            ax.plot(xs, [x * math.sin(phi) + mpa(e["c_Pa"]) * math.cos(phi) for x in xs], ls, color="k", lw=1.5,
                    label=f"{kind} envelope: {sym[0]} = {e['phi_deg']:.1f}°, {sym[1]} = {mpa(e['c_Pa']):.2f} MPa")
    ax.set_xlabel("p − back pressure (dashed: total), p' (solid: effective) [MPa]")
    ax.set_ylabel("q [MPa]")
    ax.set_title(f"stress paths, condition {ref}: every sample, one colour per σ3'")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out, ref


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


def variant_label(folder):
    """'<folder name> (<campaign file>)' of a variant campaign folder."""
    src = ""
    p = os.path.join(folder, "campaign.json")
    if os.path.exists(p):
        with open(p) as f:
            src = json.load(f).get("campaign", "")
    name = os.path.basename(os.path.normpath(folder))
    return f"{name} ({src})" if src else name


VARIANTS_BEGIN, VARIANTS_END = "<!-- variants:begin -->", "<!-- variants:end -->"
VARIANTS_HEAD = ("<h2>Switch variants beside the programme</h2>"
                 "<p>Each variant reruns some conditions with one setting changed on the programme's samples (same "
                 "seeds): differences are paired, variant − programme, mean ± standard error over the samples both "
                 "ran; <i>differs</i> = |mean| ≥ t95 standard errors (the two-sided 95 % t-quantile for that many samples).</p>")


def variant_block(folder, tabs):
    """One variant's HTML, between markers named after its folder (so --splice-variants can replace it)."""
    e = html.escape
    name = os.path.basename(os.path.normpath(folder))
    parts = [f"<!-- variant:{name}:begin -->", f"<h3>{e(variant_label(folder))}</h3>"]
    for title, headers, rows in tabs:
        parts.append(f"<p>{e(title)}:</p>" + table(headers, [[e(c) for c in r] for r in rows]))
    parts.append(f"<!-- variant:{name}:end -->")
    return "\n".join(parts)


def variants_html(variants):
    if not variants:
        return []
    return [VARIANTS_BEGIN, VARIANTS_HEAD] + [variant_block(f, t) for f, t in variants] + [VARIANTS_END]


def splice_variants(path, variants):
    """Put the variants into an existing report.html: each replaces the block of the same folder name
    or is added at the end of the variants section (made before the figures if there is none); the
    other blocks stay, so variants run after the programme's folder is gone can still be shown."""
    if not os.path.exists(path):
        fail(f"{path} not found (--splice-variants needs a report.html written by analysis/report.py)")
    with open(path, encoding="utf-8") as f:
        doc = f.read()
    if VARIANTS_BEGIN not in doc:
        if "<h2>Switch variants beside the programme</h2>" in doc:
            fail(f"{path}: its variants section has no {VARIANTS_BEGIN} / {VARIANTS_END} markers (an older report): "
                 "regenerate it with analysis/report.py, or add the markers around that section")
        anchor = "<h2>Figures</h2>" if "<h2>Figures</h2>" in doc else "</body>"
        if anchor not in doc:
            fail(f"{path}: no <h2>Figures</h2> nor </body> to put the variants before: not a report.html")
        doc = doc.replace(anchor, f"{VARIANTS_BEGIN}\n{VARIANTS_HEAD}\n{VARIANTS_END}\n{anchor}", 1)
    for folder, tabs in variants:
        name = os.path.basename(os.path.normpath(folder))
        b, e = f"<!-- variant:{name}:begin -->", f"<!-- variant:{name}:end -->"
        block = variant_block(folder, tabs)
        if b in doc and e in doc:
            doc = doc[:doc.index(b)] + block + doc[doc.index(e) + len(e):]
        else:
            doc = doc.replace(VARIANTS_END, block + "\n" + VARIANTS_END, 1)
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(doc)
    os.replace(tmp, path)
    return path


def variants_markdown(variants):
    out = []
    for folder, tabs in variants:
        out.append(f"\n**Switch variant {variant_label(folder)}**, paired with the programme's samples "
                   "(variant − programme, mean ± SE; *differs* = |mean| ≥ t95 SE):\n")
        for title, headers, rows in tabs:
            out += [f"{title}:\n", mr.md_table(headers, rows)]
    return out


def build_html(campaign, man, fits, cases, figs, found, variants=()):
    e = html.escape
    parts = [f"<h1>CU test campaign: {e(os.path.basename(os.path.normpath(campaign)))}</h1>",
             f"<p>Campaign file <code>{e(mr.portable(str(man.get('source', ''))))}</code>; {man.get('counts', {}).get('done', 0)} of "
             f"{len(cases)} cases finished, {man.get('counts', {}).get('failed', 0)} failed. Stresses are 2D invariants "
             "p = (σ1+σ3)/2, q = (σ1−σ3)/2; total stresses are relative to the back pressure.</p>"]
    def ms(cm, key, scale=1.0, nd=3):
        m, se = cm.get(key), cm.get(key + "_se")
        if m is None:
            return "–"
        return fmt(m * scale, nd) + (f" ± {fmt(se * scale, 2)}" if se is not None else "")
    rows = [[e(cm["condition"]), fmt(cm["T_K"]), fmt(mpa(cm["back_pressure_Pa"])), fmt(100 * cm["S_Hb"]),
             fmt(mpa(cm["confining_pressure_eff_Pa"])), str(cm["samples"]), ms(cm, "peak_q_Pa", 1e-6),
             ms(cm, "axial_strain_at_peak", 100), ms(cm, "max_excess_pore_pressure_Pa", 1e-6), ms(cm, "residual_q_Pa", 1e-6),
             ms(cm, "skempton_A_at_peak")] for cm in fits.get("case_means", [])]
    parts.append("<h2>Conditions and results</h2>")
    parts.append(f"<p>{fits.get('samples', 1)} sample(s) per case: mean ± standard error over the samples "
                 "(case_means.csv; every sample in cases.csv and below).</p>")
    parts.append(table(["condition", "T [K]", "back pressure [MPa]", "S_Hb [%]", "σ3' [MPa]", "samples", "peak q [MPa]",
                        "ε_a at peak [%]", "max excess u [MPa]", "residual q [MPa]", "Skempton A at peak"], rows))
    rows = []
    for c in cases:
        s = c["summary"] or {}
        rows.append([e(c["name"]), e(c["condition"]), str(c["sample"]), fmt(mpa(c["s3_Pa"] or 0)),
                     e(c["state"]) + (f" ({e(c['error'])})" if c.get("error") else ""),
                     fmt(mpa(s["peak_q_Pa"])) if s else "–",
                     fmt(100 * s["axial_strain_at_peak"]) if s else "–",
                     fmt(mpa(s["max_excess_pore_pressure_Pa"])) if s else "–",
                     fmt(mpa(s["residual_q_Pa"])) if s else "–", fmt(s.get("skempton_A_at_peak")) if s else "–",
                     f"{c['wall_s'] / 60:.1f}"])
    parts.append("<details><summary>every case and sample</summary>" +
                 table(["case", "condition", "sample", "σ3' [MPa]", "state", "peak q [MPa]", "ε_a at peak [%]",
                        "max excess u [MPa]", "residual q [MPa]", "Skempton A at peak", "wall [min]"], rows) + "</details>")
    parts.append("<h2>Strength parameters beside the manuscript's</h2>")
    parts.append(table(PARAM_HEADERS, param_rows(fits, e)))
    sr = fits.get("santamarina_ruppel", {})
    if "a" in sr:
        parts.append(f"<p>Santamarina–Ruppel (eq. 30), σ_peak = a σ3' + b q_max,c (S_Hb/n)^c over the "
                     f"'{e(sr.get('series', ''))}' series, {sr.get('points')} points, n = {e(sr.get('normaliser_n', ''))}, "
                     f"ours with q_max,c = {fmt(mpa(sr['q_maxc_Pa']), 4)} MPa from {e(sr.get('q_maxc_source', ''))}; "
                     f"[M]'s with 11.45 MPa ({e(sr.get('manuscript', {}).get('q_maxc_source', 'model.md §2'))}). "
                     f"The data identify only the product b·q_max,c, so that is what is compared.</p>")
        parts.append(table(SR_HEADERS, sr_rows(sr)))
    else:
        parts.append(f"<p>Santamarina–Ruppel fit: not fitted ({e(sr.get('error', 'no data'))}).</p>")
    parts.append("<h2>The manuscript's findings, checked against these data</h2>")
    parts.append(table(["finding", "verdict", "evidence", "what would move it (where we disagree or do not resolve)"],
                       [[e(t), f'<span class="{v.replace(" ", "-")}">{e(v)}</span>', e(ev),
                         e(fd.levers(t)) if v in (fd.CONTRADICTED, fd.UNRESOLVED, fd.MIXED, fd.UNDESCRIBED) else ""] for t, v, ev in found]))
    parts.append("<p>Each finding is decided by its effect against its standard error over the samples (every case "
                 "runs on the same samples, so effects between cases are paired differences, sample by sample): "
                 "<i>reproduced</i> = the manuscript's direction beyond t95 standard errors (the two-sided 95 % "
                 "t-quantile for that many samples: 4.30 at 3, 2.78 at 5), <i>contradicted</i> = the opposite direction "
                 "beyond t95, <i>mixed</i> = reproduced pooled but contradicted by one pooled part (a σ3') at 2 standard "
                 "errors, <i>not resolved</i> = within t95 (or one sample, or a zero standard error), <i>the form does not "
                 "describe these data</i> = a fit worse than the data's mean (R² &lt; 0). A finding [M] states for one "
                 "condition is judged on that condition. Findings stated as small, similar or near a value are judged "
                 "against the band given in their text (mean ± t95 standard errors inside it, or wholly outside).</p>")
    parts.extend(variants_html(variants))
    parts.append("<h2>Figures</h2>")
    parts.extend(img_tag(p, cap) for p, cap in figs)
    style = ("body{font-family:sans-serif;max-width:1200px;margin:2em auto;color:#222}"
             "table{border-collapse:collapse;margin:1em 0;font-size:13px}td,th{border:1px solid #bbb;padding:3px 7px}"
             "th{background:#eee}img{max-width:100%}figure{margin:1.5em 0}figcaption{font-size:13px;color:#555}"
             ".reproduced{color:#070;font-weight:bold}.contradicted{color:#a00;font-weight:bold}"
             ".not-resolved{color:#888}.insufficient-data{color:#bbb}.mixed{color:#a60;font-weight:bold}"
             ".the-form-does-not-describe-these-data{color:#a00}")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>mhbs campaign report</title>"
            f"<style>{style}</style></head><body>\n" + "\n".join(parts) + "\n</body></html>\n")


# ---------------------------------------------------------------- markdown and publishing
def timing(man, cases):
    """Wall time of the finished cases (each on one core): sum, mean bonded / clean, the sum over --jobs."""
    done = [c for c in cases if c["summary"] is not None]
    bonded = [c["wall_s"] for c in done if (c["S_Hb"] or 0) > 0]
    clean = [c["wall_s"] for c in done if not (c["S_Hb"] or 0) > 0]
    total = sum(c["wall_s"] for c in done)
    jobs = max(1, int(man.get("jobs", 1) or 1))
    return {"finished": len(done), "cases": len(cases), "case_wall_sum_s": total, "jobs": jobs,
            "mean_bonded_s": sum(bonded) / len(bonded) if bonded else None,
            "mean_clean_s": sum(clean) / len(clean) if clean else None,
            "wall_at_jobs_s": total / jobs}


def markdown(campaign, man, fits, cases, found, variants=()):
    """The findings table (finding | verdict | ours) and the strength parameters beside [M]'s, for README files."""
    t = timing(man, cases)
    per_sample = {}
    for c in cases:
        if c["summary"] is not None:
            per_sample[c["sample"]] = per_sample.get(c["sample"], 0) + 1
    ncase = len({(c["condition"], c["s3_Pa"]) for c in cases})
    full = sorted(k for k, v in per_sample.items() if v == ncase)
    out = [f"{t['finished']} of {t['cases']} CU tests finished ({ncase} cases; samples with every case finished: "
           f"{', '.join(map(str, full)) or 'none'}; finished tests per sample: "
           f"{', '.join(f's{k}: {v}' for k, v in sorted(per_sample.items()))}).\n",
           "**Findings** (paired over the samples; reproduced / contradicted = [M]'s / the opposite direction beyond "
           "the 95 % t-quantile for the samples, t95 SE; mixed = a pooled σ3' part contradicts it at 2 SE; "
           "a finding [M] states for one condition is judged on it):\n", mr.md_table(["finding ([M])", "verdict", "ours, mean ± SE", "what would move it"],
                    [[x, v, ev, fd.levers(x) if v in (fd.CONTRADICTED, fd.UNRESOLVED, fd.MIXED, fd.UNDESCRIBED) else ""] for x, v, ev in found]),
           "\n**Mohr–Coulomb envelopes** (2D invariants; per-sample fits averaged, ± standard error over the samples):\n",
           mr.md_table(PARAM_HEADERS, param_rows(fits))]
    sr = fits.get("santamarina_ruppel", {})
    if "a" in sr:
        out += [f"\n**Santamarina–Ruppel** (eq. 30 over the '{sr.get('series', '')}' series, n = {sr.get('normaliser_n', '')}, "
                f"{sr.get('points')} points):\n", mr.md_table(SR_HEADERS, sr_rows(sr))]
    else:
        out.append(f"\nSantamarina–Ruppel fit: not fitted ({sr.get('error', 'no data')}).\n")
    out += variants_markdown(variants)
    return "\n".join(out)


MARKERS = ("<!-- table1:begin -->", "<!-- table1:end -->")


def replace_between_markers(path, text):
    """Put text between the marker lines of path (both must be there, in order)."""
    with open(path) as f:
        doc = f.read()
    a, b = doc.find(MARKERS[0]), doc.find(MARKERS[1])
    if a < 0 or b < a:
        fail(f"{path}: needs the lines {MARKERS[0]} and {MARKERS[1]} (in this order) around the tables")
    with open(path, "w") as f:
        f.write(doc[:a + len(MARKERS[0])] + "\n" + text.rstrip("\n") + "\n" + doc[b:])


def publish(campaign, dest, man, cases, tables, html_path, figs):
    """Copy what a reader needs without running anything into dest: report, figures, tables, fits;
    results.md is the wall time and `tables` (markdown())."""
    import shutil
    os.makedirs(os.path.join(dest, "figures"), exist_ok=True)
    if os.path.abspath(html_path) != os.path.abspath(os.path.join(dest, "report.html")):
        shutil.copyfile(html_path, os.path.join(dest, "report.html"))
    for p, _ in figs:
        shutil.copyfile(p, os.path.join(dest, "figures", os.path.basename(p)))
    for f in ("fits.csv", "fits.json", "cases.csv", "case_means.csv"):
        src = os.path.join(campaign, f)
        if os.path.exists(src):
            shutil.copyfile(src, os.path.join(dest, f))
    t = timing(man, cases)
    def minutes(v):
        return "–" if v is None else f"{v / 60:.1f} min"
    with open(os.path.join(dest, "results.md"), "w") as f:
        f.write(f"# Campaign {os.path.basename(os.path.normpath(campaign))}: results\n\n"
                f"Campaign file `{mr.portable(str(man.get('source', '')))}`. Generated by `analysis/report.py {mr.portable(campaign)} --publish {mr.portable(dest)}`.\n\n"
                f"Wall time of the finished tests (each on one core): sum {t['case_wall_sum_s'] / 3600:.2f} h; mean "
                f"{minutes(t['mean_bonded_s'])} per bonded test, {minutes(t['mean_clean_s'])} per clean test; "
                f"{t['wall_at_jobs_s'] / 3600:.2f} h at --jobs {t['jobs']}.\n\n" + tables)
    return os.path.join(dest, "results.md")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("campaign", help="campaign folder of `mhbs campaign`")
    ap.add_argument("-o", "--output", help="HTML file (default <campaign>/report.html)")
    ap.add_argument("--markdown", metavar="FILE", help="also write the findings and strength tables as Markdown")
    ap.add_argument("--readme", metavar="FILE", help="replace the text between the lines '<!-- table1:begin -->' and "
                    "'<!-- table1:end -->' of FILE with the Markdown tables (README.md's findings table)")
    ap.add_argument("--publish", metavar="DIR", help="copy report.html, figures/, fits and case tables into DIR with "
                    "results.md (findings, parameters, wall time), e.g. docs/table1")
    ap.add_argument("--variant", metavar="DIR", action="append", default=[],
                    help="a switch-variant campaign on the same samples (analysis/compare_campaigns.py), shown beside "
                    "the programme in the report and the Markdown tables; repeatable")
    ap.add_argument("--splice-variants", metavar="HTML", help="only put the --variant comparisons into the existing "
                    "report HTML (the campaign may be a published folder, e.g. docs/table1)")
    args = ap.parse_args()
    if args.splice_variants:
        if not args.variant:
            fail("--splice-variants needs at least one --variant DIR")
        print(splice_variants(args.splice_variants, [(d, cc.compare(args.campaign, d)[0]) for d in args.variant]))
        return
    plt = mr.pyplot()
    man, fits, cases = load(args.campaign)
    variants = [(d, cc.compare(args.campaign, d)[0]) for d in args.variant]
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
            figs.append((p, f"q and mean excess pore pressure vs axial strain, {cap}: the mean over the samples with a "
                            "± SE band (one sample: that sample, named in the title); line style = σ3' (1 solid, "
                            "2 dashed, 3 dotted MPa)"))
    p = fig_peak_vs_sat(plt, cases, fits, os.path.join(fdir, "peak_vs_SHb.png"))
    if p:
        figs.append((p, "peak q vs S_Hb, mean ± SE over the samples, with eq. 30 (Santamarina–Ruppel) over the bonded "
                        "data's range: our fit (solid, drawn only when R² ≥ 0) and [M]'s parameters (dotted) ([M] Fig. 16)"))
    p = fig_phi_c_PT(plt, fits, cases, os.path.join(fdir, "phi_c_vs_P_T.png"))
    if p:
        figs.append((p, "friction angle and cohesion vs back pressure (left) and temperature (right) ([M] Fig. 14)"))
    p = fig_phi_c_sat(plt, fits, cases, os.path.join(fdir, "phi_c_vs_SHb.png"))
    if p:
        figs.append((p, "friction angle and cohesion vs S_Hb ([M] Fig. 17)"))
    p, ref = fig_paths(plt, fits, cases, os.path.join(fdir, "stress_paths.png"))
    if p:
        figs.append((p, f"total (dashed) and effective (solid) stress paths of condition {ref} with the envelopes ([M] Fig. 10c)"))
    found = fd.findings(cases, fits)
    out = args.output or os.path.join(args.campaign, "report.html")
    with open(out, "w") as f:
        f.write(build_html(args.campaign, man, fits, cases, figs, found, variants))
    print(out)
    tables = markdown(args.campaign, man, fits, cases, found, variants) if args.markdown or args.readme or args.publish else ""
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(tables)
        print(args.markdown)
    if args.readme:
        replace_between_markers(args.readme, tables)
        print(args.readme)
    if args.publish:
        print(publish(args.campaign, args.publish, man, cases, tables, out, figs))
    for t, v, ev in found:
        print(f"  [{v}] {t}: {ev}")


if __name__ == "__main__":
    main()
