"""The manuscript's findings (§6) decided as statistics over a campaign's samples.

Every case of a campaign runs on the same N samples, so an effect between two cases is taken
sample by sample (a paired difference) and averaged: its mean ± standard error (sd/√N) over
the samples decides the verdict (design.md §9), beyond the two-sided 95 % t-quantile for N
samples (t95: 4.30 at N = 3, 2.78 at N = 5):
  reproduced    the manuscript's direction beyond t95 standard errors
  contradicted  the opposite direction beyond t95 standard errors
  mixed         reproduced pooled, but one pooled part (a condition, a σ3') contradicts it at 2 SE
  not resolved  within t95 standard errors; one sample; a zero standard error
  the form does not describe these data   a fit worse than the data's mean (R² < 0)
  insufficient data  the cases the comparison needs are not in the campaign
Findings stated as "small", "similar" or "near" get a band: reproduced when mean ± t95 SE lies
inside it, contradicted when it lies wholly outside, not resolved otherwise.
A finding [M] states for one condition is judged on that condition (T268 for §6.1, [M] Fig. 10).
Relative effects are (b − a)/|a| per sample, averaged over the σ3' both cases share; each σ3' is
a pooled part.

Pure python (no numpy): used by report.py, analysis/reconcile/score.py, and tested on synthetic
case tables (tests/analysis/findings_test.py).
"""
import math

REPRODUCED, CONTRADICTED, UNRESOLVED = "reproduced", "contradicted", "not resolved"
NODATA = "insufficient data"  # the comparison cannot be formed from these cases
MIXED = "mixed"  # reproduced pooled, but contradicted on at least one of the pooled parts
UNDESCRIBED = "the form does not describe these data"  # a fit worse than the data's mean (R² < 0)
Z_PART = 2.0  # standard errors at which one pooled part contradicts the pooled trend

# Two-sided 95 % Student-t quantiles t(0.975, dof) (dof = samples − 1); between two tabulated
# dof the smaller dof's (larger) quantile is used.
_T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262,
        10: 2.228, 11: 2.201, 12: 2.179, 13: 2.160, 14: 2.145, 15: 2.131, 16: 2.120, 17: 2.110,
        18: 2.101, 19: 2.093, 20: 2.086, 22: 2.074, 24: 2.064, 26: 2.056, 28: 2.048, 30: 2.042,
        40: 2.021, 60: 2.000, 120: 1.980}


def t95(n):
    """The two-sided 95 % t-quantile for the mean of n samples (n − 1 degrees of freedom);
    NaN for n < 2 (one sample decides nothing)."""
    if n is None or n < 2:
        return math.nan
    dof = n - 1
    if dof > 120:
        return 1.960
    return _T95[max(k for k in _T95 if k <= dof)]


# What in the model or in [M]'s reading would move each finding (model.md §8's switches and
# the scene's), for the report's disagreements; measured effects are cited where a study has them.
LEVERS = [
    ("strain softening", "the clean skeleton's dilatancy: rolling resistance (dem.contact.rolling_coefficient), "
     "the sample's density (e_p of sample_prep.toml), damping_ratio; bonded: the bond strength (rho_MH, T_ratio_kelvin)"),
    ("excess pore pressure rises to its maximum", "the pressure transfer: the wall caps u at σ3' (walls cannot pull), "
     "stages.shear.pressure_transfer = \"membrane\" lets bonds hold tension (docs/studies/transfer/README.md)"),
    ("peak q increases with σ3'", "the bond order: dem.bonds.formed = \"after_consolidation\" (+7.0 ± 1.5 % from 1 to 3 MPa "
     "on T268, 3 samples, docs/studies/transfer/README.md; [M] §5.2's order breaks 18–19 % of the bonds at 3 MPa); "
     "R_cb (rho_MH, T_ratio_kelvin), envelope_reading B, bond_stiffness_rule; the membrane transfer at 1 MPa"),
    ("maximum excess pore pressure increases with σ3'", "the pressure transfer (wall: u stops near σ3')"),
    ("residual q is close to the clean sand's", "broken bonds leave no debris in the model; rolling_length (B) of the "
     "bonded contacts"),
    ("lower temperature", "T_ratio_kelvin (T/T0 in kelvin flattens the temperature dependence of q_t, q_c, E), rho_MH"),
    ("temperature has a small impact", "the pressure transfer (with the wall every bonded peak comes at u ≈ σ3')"),
    ("higher back pressure", "p_c = back pressure in the hydrate fits (model.md §2); T_ratio_kelvin, rho_MH"),
    ("pore-pressure histories of similar magnitude", "the pressure transfer (wall: u ≈ σ3' at the peak)"),
    ("total φ and c increase", "the envelopes of peaks capped at u = σ3' (pressure transfer) and of the bond "
     "order's consolidation damage at 3 MPa (dem.bonds.formed)"),
    ("peak strength enhanced by S_Hb", "the bond widths from S_Hb (model.md §3.1), bond_stiffness_rule"),
    ("maximum excess pore pressure enhanced by S_Hb", "the pressure transfer (wall: u ≈ σ3' at the peak)"),
    ("φ' and φ fall from S_Hb", "dem.bonds.formed (the falling σ3' trend gives a low or negative φ'), the pressure transfer"),
    ("φ' rises again", "dem.bonds.bond_stiffness_rule = \"EBt/h\" (φ'(50 %) − φ'(25 %) −5.2 ± 1.5° → −0.2 ± 1.1° on "
     "1 and 3 MPa, 3 samples, docs/table1/literal/variant_bond_stiffness.md), dem.bonds.formed, the pressure transfer"),
    ("total cohesion rises", "R_cb (rho_MH, T_ratio_kelvin), envelope_reading"),
    ("saturation exponent", "the S_Hb → bond-width rule and the σ3' trend inside each saturation's peaks "
     "(dem.bonds.formed); not [fit] sr_normaliser (porosity: c −0.20 → −0.10, docs/table1/literal/variant_sr_porosity.md)"),
    ("Skempton's A", "the pressure transfer (wall: Δu stops at σ3'); dem.bonds.bond_stiffness_rule = \"EBt/h\" "
     "(A(S50) − A(S25) +0.014 ± 0.008 → −0.114 ± 0.008, docs/table1/literal/variant_bond_stiffness.md)"),
]


def levers(text):
    """What would move a finding (the LEVERS entry its text names), or '' if none."""
    for key, what in LEVERS:
        if key in text:
            return what
    return ""


def mean_se(xs):
    """(mean, standard error, n) of the finite values (a list, or a {sample: value} dict); SE is
    NaN for n < 2."""
    v = [x for x in (xs.values() if isinstance(xs, dict) else xs) if x is not None and math.isfinite(x)]
    n = len(v)
    if n == 0:
        return math.nan, math.nan, 0
    m = sum(v) / n
    if n < 2:
        return m, math.nan, n
    var = sum((x - m) ** 2 for x in v) / (n - 1)
    return m, math.sqrt(var / n), n


def _resolvable(m, se, n):
    return math.isfinite(m) and math.isfinite(se) and se > 0 and n is not None and n >= 2


def direction(m, se, sign, n):
    """Verdict of an effect of mean m ± se over n samples whose expected sign is `sign` (+1 or −1):
    decided beyond t95(n) standard errors."""
    if not _resolvable(m, se, n):
        return UNRESOLVED
    t = t95(n)
    if sign * m > 0 and abs(m) >= t * se:
        return REPRODUCED
    if sign * m < 0 and abs(m) >= t * se:
        return CONTRADICTED
    return UNRESOLVED


def band(m, se, lo, hi, n):
    """Verdict of a value m ± se over n samples that the manuscript puts in [lo, hi]: reproduced
    when m ± t95(n)·se lies inside, contradicted when it lies wholly outside."""
    if not _resolvable(m, se, n):
        return UNRESOLVED
    t = t95(n)
    if lo <= m - t * se and m + t * se <= hi:
        return REPRODUCED
    if m + t * se < lo or m - t * se > hi:
        return CONTRADICTED
    return UNRESOLVED


def part_contradicts(m, se, sign=None, lo=None, hi=None):
    """Whether one pooled part (a condition or a σ3') contradicts the pooled trend at Z_PART
    standard errors: the opposite sign (direction), or wholly outside the band."""
    if not (math.isfinite(m) and math.isfinite(se) and se > 0):
        return False
    if sign is not None:
        return sign * m < 0 and abs(m) >= Z_PART * se
    return m + Z_PART * se < lo or m - Z_PART * se > hi


def pooled(verdict, parts, sign=None, lo=None, hi=None):
    """A pooled verdict checked against its parts ({name: {sample: value}}): reproduced stays
    reproduced only when no part contradicts it at Z_PART standard errors, else it is mixed.
    Returns (verdict, note)."""
    bad = [k for k, v in parts.items() if part_contradicts(*mean_se(v)[:2], sign=sign, lo=lo, hi=hi)]
    if verdict == REPRODUCED and bad:
        return MIXED, f"mixed: {len(bad)} of {len(parts)} parts contradict it ({', '.join(str(b) for b in bad)})"
    if bad:
        return verdict, f"{len(bad)} of {len(parts)} parts against it ({', '.join(str(b) for b in bad)})"
    return verdict, ""


def note_se(m, se, n):
    """The evidence's note on a statistic that cannot decide."""
    if not n:
        return "no data"
    if n < 2:
        return "one sample: no standard error"
    if math.isfinite(se) and se == 0:
        return "zero standard error (the same value on every sample): not resolved"
    return ""


def combine(*verdicts):
    """All parts reproduced → reproduced; any part contradicted → contradicted; a mixed part with
    none contradicted → mixed; else not resolved."""
    if verdicts and all(v == REPRODUCED for v in verdicts):
        return REPRODUCED
    if any(v == CONTRADICTED for v in verdicts):
        return CONTRADICTED
    if any(v == MIXED for v in verdicts):
        return MIXED
    if any(v == UNDESCRIBED for v in verdicts):
        return UNDESCRIBED
    return UNRESOLVED


def pm(m, se, n, scale=1.0, unit="", nd=3):
    """'m ± se unit (n samples)' for the evidence column."""
    if not math.isfinite(m):
        return "–"
    s = f"{m * scale:.{nd}g}"
    s += f" ± {se * scale:.2g}" if math.isfinite(se) else " (no standard error)"
    return s + unit + f" ({n} sample{'s' if n != 1 else ''})"


class Ensemble:
    """The finished cases as values[(condition, σ3')][sample] = summary, with each condition's
    T, back pressure, S_Hb and series."""

    def __init__(self, cases):
        self.values, self.info = {}, {}
        for c in cases:
            if c.get("summary") is None:
                continue
            key = (c["condition"], c["s3_Pa"])
            self.values.setdefault(key, {})[c.get("sample", 1)] = c
            self.info.setdefault(c["condition"], {"T_K": c["T_K"], "P_Pa": c["P_Pa"], "S_Hb": c["S_Hb"],
                                                  "series": c.get("series", [])})
        self.samples = sorted({s for v in self.values.values() for s in v})

    def conditions(self, series=None):
        return [k for k, i in self.info.items() if series is None or series in i["series"]]

    def s3(self, cond):
        return sorted(s for (k, s) in self.values if k == cond)

    def get(self, cond, s3, sample, key):
        c = self.values.get((cond, s3), {}).get(sample)
        if c is None:
            return None
        v = key(c) if callable(key) else c["summary"].get(key)
        return v if v is not None and math.isfinite(v) else None

    def per_sample(self, fn):
        """{sample: fn(sample)} where fn gives a value (not None)."""
        return {s: v for s, v in ((s, fn(s)) for s in self.samples) if v is not None}

    def paired_rel(self, a, b, key, relative=True):
        """Per sample, the mean over the shared σ3' of (v_b − v_a)/|v_a| (or v_b − v_a)."""
        shared = [s for s in self.s3(a) if s in self.s3(b)]

        def one(sample):
            d = []
            for s3 in shared:
                va, vb = self.get(a, s3, sample, key), self.get(b, s3, sample, key)
                if va is not None and vb is not None and (not relative or va != 0):
                    d.append((vb - va) / abs(va) if relative else vb - va)
            return sum(d) / len(d) if d else None
        return self.per_sample(one)

    def paired_parts(self, a, b, key, relative=True):
        """{σ3' [MPa]: {sample: (v_b − v_a)/|v_a| (or v_b − v_a)}} over the σ3' both share."""
        out = {}
        for s3 in [x for x in self.s3(a) if x in self.s3(b)]:
            def one(sample, s3=s3):
                va, vb = self.get(a, s3, sample, key), self.get(b, s3, sample, key)
                if va is None or vb is None or (relative and va == 0):
                    return None
                return (vb - va) / abs(va) if relative else vb - va
            out[f"{s3 / 1e6:g} MPa"] = self.per_sample(one)
        return out

    def parts_s3(self, cond, fn):
        """{σ3' [MPa]: {sample: fn(case)}} of one condition."""
        out = {}
        for s3 in self.s3(cond):
            vals = {smp: _safe(fn, c) for smp, c in self.values[(cond, s3)].items()}
            out[f"{s3 / 1e6:g} MPa"] = {k: v for k, v in vals.items() if v is not None and math.isfinite(v)}
        return out

    def missing(self, conds):
        """'cond σ3' sN' of every case of `conds` that some sample has and another lacks."""
        out = []
        for cond in conds:
            for s3 in self.s3(cond):
                have = self.values.get((cond, s3), {})
                out += [f"{cond} {s3 / 1e6:g} MPa s{smp}" for smp in self.samples if smp not in have]
        return out

    def over_s3(self, cond, fn):
        """Per sample, the mean over cond's σ3' of fn(case) (None values left out)."""
        def one(sample):
            v = [_safe(fn, self.values[(cond, s3)][sample]) for s3 in self.s3(cond) if sample in self.values[(cond, s3)]]
            v = [x for x in v if x is not None and math.isfinite(x)]
            return sum(v) / len(v) if v else None
        return self.per_sample(one)

    def s3_trend(self, cond, key):
        """Per sample, (v at the highest σ3' − v at the lowest)/|v at the lowest|."""
        s = self.s3(cond)
        if len(s) < 2:
            return {}

        def one(sample):
            lo, hi = self.get(cond, s[0], sample, key), self.get(cond, s[-1], sample, key)
            return (hi - lo) / abs(lo) if lo and hi is not None else None
        return self.per_sample(one)


def _safe(fn, case):
    """fn(case), or None where the case lacks what fn reads (a published table without a column)."""
    try:
        return fn(case)
    except (KeyError, TypeError, ZeroDivisionError):
        return None


def across(per_condition):
    """Per sample, the mean over conditions of {sample: value} dicts (samples every dict has)."""
    if not per_condition:
        return {}
    common = set.intersection(*(set(d) for d in per_condition))
    return {s: sum(d[s] for d in per_condition) / len(per_condition) for s in sorted(common)}


def envelope_per_sample(fits, cond, kind):
    """{sample: (phi_deg, c_Pa)} of a condition's effective or total envelope (one sample: the fit)."""
    for e in fits.get("envelopes", []):
        if e.get("condition") != cond:
            continue
        x = e.get(kind, {})
        if "per_sample" in x:
            return {p["sample"]: (p["phi_deg"], p["c_Pa"]) for p in x["per_sample"]}
        if "phi_deg" in x:
            return {1: (x["phi_deg"], x["c_Pa"])}
    return {}


def envelope_diff(fits, a, b, kind, which):
    """Per sample, envelope parameter (0 phi, 1 c) of b minus that of a."""
    ea, eb = envelope_per_sample(fits, a, kind), envelope_per_sample(fits, b, kind)
    return [eb[s][which] - ea[s][which] for s in sorted(ea) if s in eb]


def series_ends(ens, series, key):
    """The series' conditions with the lowest and highest `key` (T_K, P_Pa, S_Hb)."""
    conds = sorted(ens.conditions(series), key=lambda k: ens.info[k][key])
    return (conds[0], conds[-1]) if len(conds) >= 2 else (None, None)


def reference_condition(ens):
    conds = ens.conditions()
    for pref in ("T268", "reference"):
        if pref in conds:
            return pref
    bonded = [k for k in conds if (ens.info[k]["S_Hb"] or 0) > 0]
    return bonded[0] if bonded else (conds[0] if conds else None)


def findings(cases, fits, series_of=None):
    """Each of [M]'s findings (and one from the laboratory), decided on the data:
    a list of (finding, verdict, evidence). `cases` as report.load gives them (condition, sample,
    s3_Pa, T_K, P_Pa, S_Hb, series, summary, ts); `fits` is fits.json."""
    ens = Ensemble(cases)
    out = []

    def add(text, verdict, evidence, stats=(), conds=()):
        notes = [x for x in (note_se(*st) for st in stats) if x]
        if verdict == UNRESOLVED and len(ens.samples) < 2 and not notes:
            notes.append("one sample: no standard error of a paired difference")
        miss = ens.missing(conds)
        if miss:
            notes.append("missing: " + ", ".join(miss))
        if notes:
            evidence += "; " + "; ".join(dict.fromkeys(notes))
        out.append((text, verdict, evidence))

    def pooled_band(parts, lo, hi):
        """Band verdict of the per-sample mean over the parts, checked part by part."""
        vals = across([v for v in parts.values() if v])
        m, se, n = mean_se(vals)
        v, note = pooled(band(m, se, lo, hi, n), parts, lo=lo, hi=hi)
        return v, (m, se, n), note

    def pooled_dir(parts, sign):
        vals = across([v for v in parts.values() if v])
        m, se, n = mean_se(vals)
        v, note = pooled(direction(m, se, sign, n), parts, sign=sign)
        return v, (m, se, n), note

    def extra(note):
        return f"; {note}" if note else ""

    ref = reference_condition(ens)
    if ref:
        soft = ens.parts_s3(ref, lambda c: 1 - c["summary"]["residual_q_Pa"] / c["summary"]["peak_q_Pa"])
        eps = ens.parts_s3(ref, lambda c: 100 * c["summary"]["axial_strain_at_peak"])
        vs, st_s, ns = pooled_band(soft, 0.15, 1.0)
        ve, st_e, ne = pooled_band(eps, 0.3, 2.0)
        per = ", ".join(f"{k}: {pm(*mean_se(v), 1, ' %')}" for k, v in eps.items())
        add(f"§6.1 strain softening (residual q ≥ 15 % below the peak) with the peak near 1 % axial strain ({ref})",
            combine(vs, ve) if st_s[2] and st_e[2] else NODATA,
            f"softening 1 − residual/peak {pm(*st_s, 100, ' %')}{extra(ns)}; ε_a at peak {pm(*st_e, 1, ' %')} "
            f"(per σ3': {per}){extra(ne)}", (st_s, st_e), [ref])
        eu = ens.parts_s3(ref, lambda c: 100 * c["summary"]["axial_strain_at_max_excess_pore_pressure"])

        def decline(c):
            u = (c.get("ts") or {}).get("u_excess_mean_Pa")
            return 1 - u[-1] / max(u) if u and max(u) > 0 else None
        dec = ens.parts_s3(ref, decline)
        vu, st_u, nu = pooled_band(eu, 0.5, 1.5)
        vd, st_d, nd = pooled_band(dec, 0.2, 1.0)
        add(f"§6.1 excess pore pressure rises to its maximum near 0.75–1 % axial strain (0.5–1.5 %), then declines by ≥ 20 % ({ref})",
            combine(vu, vd) if st_u[2] and st_d[2] else NODATA,
            f"ε_a at max u {pm(*st_u, 1, ' %')}{extra(nu)}; decline to the end 1 − u_end/u_max {pm(*st_d, 100, ' %')}{extra(nd)}",
            (st_u, st_d), [ref])

        # §6.1 states the σ3' trends for [M] Fig. 10: the reference condition
        for key, what in (("peak_q_Pa", "peak q"), ("max_excess_pore_pressure_Pa", "maximum excess pore pressure")):
            st = mean_se(ens.s3_trend(ref, key))
            add(f"§6.1 {what} increases with σ3' ({ref})", direction(*st[:2], +1, st[2]) if st[2] else NODATA,
                f"(highest − lowest σ3')/lowest on {ref}: {pm(*st, 100, ' %')}", (st,), [ref])

    clean = "clean" if "clean" in ens.info else None
    text = "§6.1 the bonded samples' residual q is close to the clean sand's (within ± 15 %)"
    if clean and ref and ref != clean:
        parts = ens.paired_parts(clean, ref, "residual_q_Pa")
        v, st, note = pooled_band(parts, -0.15, 0.15)
        add(text, v if st[2] else NODATA, f"{ref}/clean − 1 ([M] Fig. 10a), mean over σ3': {pm(*st, 100, ' %')}{extra(note)}",
            (st,), [clean, ref])
    else:
        add(text, NODATA, "needs the clean condition and the reference condition")

    def trend(series, key, qty, sign, text, label, rel_band=None):
        lo, hi = series_ends(ens, series, key)
        if lo is None:
            add(text, NODATA, f"fewer than 2 conditions in the {series} series")
            return
        parts = ens.paired_parts(lo, hi, qty)
        if rel_band:
            v, st, note = pooled_band(parts, -rel_band, rel_band)
        else:
            v, st, note = pooled_dir(parts, sign)
        add(text, v if st[2] else NODATA, f"{label} ({hi} vs {lo}), mean over σ3': {pm(*st, 100, ' %')}{extra(note)}",
            (st,), [lo, hi])

    trend("temperature", "T_K", "peak_q_Pa", -1, "§6.2 lower temperature → higher peak strength",
          "peak q, highest T relative to lowest")
    trend("temperature", "T_K", "max_excess_pore_pressure_Pa", 0,
          "§6.2 temperature has a small impact on the maximum excess pore pressure (within ± 15 %)",
          "max u, highest T relative to lowest", rel_band=0.15)
    trend("back_pressure", "P_Pa", "peak_q_Pa", +1, "§6.2 higher back pressure → higher peak strength",
          "peak q, highest back pressure relative to lowest")
    trend("back_pressure", "P_Pa", "max_excess_pore_pressure_Pa", 0,
          "§6.2 pore-pressure histories of similar magnitude across back pressures (max u within ± 15 %)",
          "max u, highest back pressure relative to lowest", rel_band=0.15)

    for series, key, label, sign in (("back_pressure", "P_Pa", "back pressure", +1),
                                     ("temperature", "T_K", "falling temperature", -1)):
        lo, hi = series_ends(ens, series, key)
        text = f"§6.2 total φ and c increase with {label}"
        if lo is None:
            add(text, NODATA, "fewer than 2 envelopes")
            continue
        sp_, sc_ = mean_se(envelope_diff(fits, lo, hi, "total", 0)), mean_se(envelope_diff(fits, lo, hi, "total", 1))
        add(text, combine(direction(*sp_[:2], sign, sp_[2]), direction(*sc_[:2], sign, sc_[2])) if sp_[2] else NODATA,
            f"{hi} − {lo}: Δφ {pm(*sp_, 1, '°')}; Δc {pm(*sc_, 1e-6, ' MPa')}", (sp_, sc_), [lo, hi])

    trend("saturation", "S_Hb", "peak_q_Pa", +1, "§6.3 peak strength enhanced by S_Hb",
          "peak q, highest S_Hb relative to lowest")
    trend("saturation", "S_Hb", "max_excess_pore_pressure_Pa", +1, "§6.3 maximum excess pore pressure enhanced by S_Hb",
          "max u, highest S_Hb relative to lowest")

    sat = sorted(ens.conditions("saturation"), key=lambda k: ens.info[k]["S_Hb"])
    at = {round(ens.info[k]["S_Hb"], 6): k for k in sat}
    if 0.0 in at and 0.25 in at:
        de = mean_se(envelope_diff(fits, at[0.0], at[0.25], "effective", 0))
        dt = mean_se(envelope_diff(fits, at[0.0], at[0.25], "total", 0))
        add("§6.3 φ' and φ fall from S_Hb = 0 to 25 % ([M]: 21.1°/16.8° → 17.3°/7.36°)",
            combine(direction(*de[:2], -1, de[2]), direction(*dt[:2], -1, dt[2])) if de[2] else NODATA,
            f"Δφ' {pm(*de, 1, '°')}; Δφ {pm(*dt, 1, '°')}", (de, dt), [at[0.0], at[0.25]])
    else:
        add("§6.3 φ' and φ fall from S_Hb = 0 to 25 %", NODATA, "needs envelopes at S_Hb = 0 and 25 %")

    def envelope_rise(conds, kind, which, text, manuscript, missing, name, scale, unit):
        # an envelope parameter rising from the first to the last of `conds`, paired per sample
        if len(conds) < 2:  # the same text as with data: tables of two campaigns pair by it
            add(f"{text} ({manuscript})", NODATA, missing)
            return
        d = mean_se(envelope_diff(fits, conds[0], conds[-1], kind, which))
        add(f"{text} ({manuscript})", direction(*d[:2], +1, d[2]) if d[2] else NODATA,
            f"{name}({conds[-1]}) − {name}({conds[0]}): {pm(*d, scale, unit)}", (d,), [conds[0], conds[-1]])

    envelope_rise([k for k in sat if ens.info[k]["S_Hb"] >= 0.25 - 1e-9], "effective", 0,
                  "§6.3 φ' rises again from S_Hb = 25 to 50 %", "[M]: to about 23°",
                  "needs envelopes at 2 saturations ≥ 25 %", "φ'", 1, "°")
    envelope_rise(sat, "total", 1, "§6.3 total cohesion rises with S_Hb", "[M]: from 0 to about 1.5 MPa",
                  "fewer than 2 envelopes", "c", 1e-6, " MPa")
    sr = fits.get("santamarina_ruppel", {})
    text = "§6.3 the saturation exponent of eq. 30 is near 1.15 (0.9–1.4; weaker than the THF tests' 2)"
    if "c" in sr:
        v, ev = sr_verdict(sr, "c", 0.9, 1.4)
        add(text, v, ev)
    else:
        add(text, NODATA, sr.get("error", "not fitted"))
    # laboratory CU tests on hydrate-bearing sand (e.g. Wei et al. 2022): A at failure falls as S_h rises
    lo, hi = series_ends(ens, "saturation", "S_Hb")
    text = "lab: Skempton's A at failure falls as S_Hb rises (Wei et al. 2022; not in [M])"
    if lo is None:
        add(text, NODATA, "fewer than 2 conditions in the saturation series")
    else:
        v, st, note = pooled_dir(ens.paired_parts(lo, hi, "skempton_A_at_peak", relative=False), -1)
        add(text, v if st[2] else NODATA, f"A({hi}) − A({lo}), mean over σ3': {pm(*st)}{extra(note)}", (st,), [lo, hi])
    return out


def sr_per_sample(sr, key):
    """{sample: value} of one parameter of the per-sample eq. 30 fits, or the single fit's."""
    if sr.get("per_sample"):
        return {p["sample"]: p[key] for p in sr["per_sample"] if p.get(key) is not None}
    return {1: sr[key]} if sr.get(key) is not None else {}


def sr_described(sr):
    """False when eq. 30 fits the data worse than their mean (R² < 0: on the samples' fits, their
    mean R²; else the fit's)."""
    ps = [p.get("r2") for p in sr.get("per_sample", []) if p.get("r2") is not None]
    r2 = sum(ps) / len(ps) if ps else sr.get("r2")
    return r2 is None or not math.isfinite(r2) or r2 >= 0, r2


def sr_verdict(sr, key, lo, hi):
    """A band verdict on one eq. 30 parameter over the samples' fits: one sample (the regression's
    own standard error) decides nothing, and a form worse than the mean describes nothing."""
    ok, r2 = sr_described(sr)
    m, se, n = mean_se(sr_per_sample(sr, key))
    ev = f"{key} = {pm(m, se, n)} (standard error over the samples' fits)"
    if not ok:
        return UNDESCRIBED, ev + f"; R² = {r2:.2f} < 0: eq. 30 fits worse than the data's mean, so its parameters are not results"
    note = note_se(m, se, n)
    return band(m, se, lo, hi, n), ev + (f"; {note}" if note else "")
