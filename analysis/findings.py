"""The manuscript's findings (§6) decided as statistics over a campaign's samples.

Every case of a campaign runs on the same N samples, so an effect between two cases is taken
sample by sample (a paired difference) and averaged: its mean ± standard error (sd/√N) over
the samples decides the verdict (DESIGN.md §9):
  reproduced    the manuscript's direction at ≥ 2 standard errors
  contradicted  the opposite direction at ≥ 2 standard errors
  not resolved  within 2 standard errors (or one sample: no standard error)
  insufficient data  the cases the comparison needs are not in the campaign
Findings stated as "small", "similar" or "near" get a band: reproduced when mean ± 2 SE lies
inside it, contradicted when mean ± 2 SE lies wholly outside, not resolved otherwise.
Relative effects are (b − a)/|a| per sample, averaged over the σ3' both cases share.

Pure python (no numpy): used by report.py and tested on synthetic case tables
(tests/analysis/findings_test.py).
"""
import math

REPRODUCED, CONTRADICTED, UNRESOLVED = "reproduced", "contradicted", "not resolved"
NODATA = "insufficient data"  # the comparison cannot be formed from these cases
Z = 2.0  # standard errors for a decision


# What in the model or in [M]'s reading would move each finding (physics.md §8's switches and
# the scene's), for the report's disagreements; measured effects are cited where a study has them.
LEVERS = [
    ("strain softening", "the clean skeleton's dilatancy: rolling resistance (dem.contact.rolling_coefficient), "
     "the sample's density (e_p of sample_prep.toml), damping_ratio; bonded: the bond strength (rho_MH, T_ratio_kelvin)"),
    ("excess pore pressure rises to its maximum", "the pressure transfer: the wall caps u at σ3' (walls cannot pull), "
     "stages.shear.pressure_transfer = \"membrane\" lets bonds hold tension (docs/studies/transfer.md)"),
    ("peak q increases with σ3'", "the bond order: dem.bonds.formed = \"after_consolidation\" (+7.0 ± 1.5 % from 1 to 3 MPa "
     "on T268, 3 samples, docs/studies/transfer.md; [M] §5.2's order breaks 18–19 % of the bonds at 3 MPa); "
     "R_cb (rho_MH, T_ratio_kelvin), envelope_reading B, bond_stiffness_rule; the membrane transfer at 1 MPa"),
    ("maximum excess pore pressure increases with σ3'", "the pressure transfer (wall: u stops near σ3')"),
    ("residual q is close to the clean sand's", "broken bonds leave no debris in the model; rolling_length (B) of the "
     "bonded contacts"),
    ("lower temperature", "T_ratio_kelvin (T/T0 in kelvin flattens the temperature dependence of q_t, q_c, E), rho_MH"),
    ("temperature has a small impact", "the pressure transfer (with the wall every bonded peak comes at u ≈ σ3')"),
    ("higher back pressure", "p_c = back pressure in the hydrate fits (physics.md §2); T_ratio_kelvin, rho_MH"),
    ("pore-pressure histories of similar magnitude", "the pressure transfer (wall: u ≈ σ3' at the peak)"),
    ("total φ and c increase", "the envelopes of peaks capped at u = σ3' (pressure transfer) and of the bond "
     "order's consolidation damage at 3 MPa (dem.bonds.formed)"),
    ("peak strength enhanced by S_Hb", "the bond widths from S_Hb (physics.md §3.1), bond_stiffness_rule"),
    ("maximum excess pore pressure enhanced by S_Hb", "the pressure transfer (wall: u ≈ σ3' at the peak)"),
    ("φ' and φ fall from S_Hb", "dem.bonds.formed (the falling σ3' trend gives a low or negative φ'), the pressure transfer"),
    ("φ' rises again", "dem.bonds.bond_stiffness_rule = \"EBt/h\" (φ'(50 %) − φ'(25 %) −5.2 ± 1.5° → −0.2 ± 1.1° on "
     "1 and 3 MPa, 3 samples, docs/table1/variant_bond_stiffness.md), dem.bonds.formed, the pressure transfer"),
    ("total cohesion rises", "R_cb (rho_MH, T_ratio_kelvin), envelope_reading"),
    ("saturation exponent", "the S_Hb → bond-width rule and the σ3' trend inside each saturation's peaks "
     "(dem.bonds.formed); not [fit] sr_normaliser (porosity: c −0.20 → −0.10, docs/table1/variant_sr_porosity.md)"),
    ("Skempton's A", "the pressure transfer (wall: Δu stops at σ3'); dem.bonds.bond_stiffness_rule = \"EBt/h\" "
     "(A(S50) − A(S25) +0.014 ± 0.008 → −0.114 ± 0.008, docs/table1/variant_bond_stiffness.md)"),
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


def direction(m, se, sign):
    """Verdict of an effect of mean m ± se whose expected sign is `sign` (+1 or −1)."""
    if not math.isfinite(m) or not math.isfinite(se):
        return UNRESOLVED
    if sign * m > 0 and abs(m) >= Z * se:
        return REPRODUCED
    if sign * m < 0 and abs(m) >= Z * se:
        return CONTRADICTED
    return UNRESOLVED


def band(m, se, lo, hi):
    """Verdict of a value m ± se that the manuscript puts in [lo, hi]."""
    if not math.isfinite(m) or not math.isfinite(se):
        return UNRESOLVED
    if lo <= m - Z * se and m + Z * se <= hi:
        return REPRODUCED
    if m + Z * se < lo or m - Z * se > hi:
        return CONTRADICTED
    return UNRESOLVED


def combine(*verdicts):
    """All parts reproduced → reproduced; any part contradicted → contradicted; else not resolved."""
    if verdicts and all(v == REPRODUCED for v in verdicts):
        return REPRODUCED
    if any(v == CONTRADICTED for v in verdicts):
        return CONTRADICTED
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

    def over_s3(self, cond, fn):
        """Per sample, the mean over cond's σ3' of fn(case) (None values left out)."""
        def one(sample):
            v = [fn(self.values[(cond, s3)][sample]) for s3 in self.s3(cond) if sample in self.values[(cond, s3)]]
            v = [x for x in v if x is not None and math.isfinite(x)]
            return sum(v) / len(v) if v else None
        return self.per_sample(one)

    def s3_trend(self, cond, key):
        """Per sample, (v at the highest σ3' − v at the lowest)/|v at the lowest|."""
        s = self.s3(cond)
        if len(s) < 2:
            return []

        def one(sample):
            lo, hi = self.get(cond, s[0], sample, key), self.get(cond, s[-1], sample, key)
            return (hi - lo) / abs(lo) if lo and hi is not None else None
        return self.per_sample(one)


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

    def add(text, verdict, evidence):
        if len(ens.samples) < 2 and verdict == UNRESOLVED:
            evidence += "; one sample: no standard error of a paired difference"
        out.append((text, verdict, evidence))

    ref = reference_condition(ens)
    if ref:
        soft = ens.over_s3(ref, lambda c: 1 - c["summary"]["residual_q_Pa"] / c["summary"]["peak_q_Pa"])
        eps = ens.over_s3(ref, lambda c: 100 * c["summary"]["axial_strain_at_peak"])
        (ms, ss, n), (me, se_, _) = mean_se(soft), mean_se(eps)
        add(f"§6.1 strain softening (residual q ≥ 15 % below the peak) with the peak near 1 % axial strain ({ref})",
            combine(band(ms, ss, 0.15, 1.0), band(me, se_, 0.3, 2.0)),
            f"softening 1 − residual/peak {pm(ms, ss, n, 100, ' %')}; ε_a at peak {pm(me, se_, n, 1, ' %')}")
        eu = ens.over_s3(ref, lambda c: 100 * c["summary"]["axial_strain_at_max_excess_pore_pressure"])

        def decline(c):
            u = (c.get("ts") or {}).get("u_excess_mean_Pa")
            return 1 - u[-1] / max(u) if u and max(u) > 0 else None
        dec = ens.over_s3(ref, decline)
        (mu, su, n), (md, sd, nd) = mean_se(eu), mean_se(dec)
        add(f"§6.1 excess pore pressure rises to its maximum near 0.75–1 % axial strain (0.5–1.5 %), then declines by ≥ 20 % ({ref})",
            combine(band(mu, su, 0.5, 1.5), band(md, sd, 0.2, 1.0)),
            f"ε_a at max u {pm(mu, su, n, 1, ' %')}; decline to the end 1 − u_end/u_max {pm(md, sd, nd, 100, ' %')}")

    for key, what in (("peak_q_Pa", "peak q"), ("max_excess_pore_pressure_Pa", "maximum excess pore pressure")):
        per_cond = {k: ens.s3_trend(k, key) for k in ens.conditions() if len(ens.s3(k)) >= 2}

        vals = across([v for v in per_cond.values() if v])
        m, se, n = mean_se(vals)
        ok = sum(direction(*mean_se(v)[:2], +1) == REPRODUCED for v in per_cond.values())
        bad = sum(direction(*mean_se(v)[:2], +1) == CONTRADICTED for v in per_cond.values())
        add(f"§6.1 {what} increases with σ3'", direction(m, se, +1) if n else NODATA,
            f"(highest − lowest σ3')/lowest, mean over {len(per_cond)} conditions: {pm(m, se, n, 100, ' %')}; "
            f"rises at ≥ 2 SE in {ok}, falls at ≥ 2 SE in {bad} of {len(per_cond)} conditions")

    clean = "clean" if "clean" in ens.info else None
    if clean:
        ci = ens.info[clean]
        bonded = [k for k, i in ens.info.items() if (i["S_Hb"] or 0) > 0 and i["T_K"] == ci["T_K"] and i["P_Pa"] == ci["P_Pa"]]
        per = [v for v in (ens.paired_rel(clean, b, "residual_q_Pa") for b in bonded) if v]
        m, se, n = mean_se(across(per))
        add("§6.1 the bonded samples' residual q is close to the clean sand's (within ± 15 %)",
            band(m, se, -0.15, 0.15) if n else NODATA,
            f"bonded/clean − 1 at the clean sand's T and back pressure, mean over {len(per)} conditions: {pm(m, se, n, 100, ' %')}")
    else:
        add("§6.1 the bonded samples' residual q is close to the clean sand's (within ± 15 %)", NODATA,
            "needs the clean condition")

    def trend(series, key, qty, sign, text, label, rel_band=None):
        lo, hi = series_ends(ens, series, key)
        if lo is None:
            add(text, NODATA, f"fewer than 2 conditions in the {series} series")
            return
        vals = ens.paired_rel(lo, hi, qty)
        m, se, n = mean_se(vals)
        v = (band(m, se, -rel_band, rel_band) if rel_band else direction(m, se, sign)) if n else NODATA
        add(text, v, f"{label} ({hi} vs {lo}): {pm(m, se, n, 100, ' %')}")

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
        (mp, sp, n), (mc, sc, _) = mean_se(envelope_diff(fits, lo, hi, "total", 0)), mean_se(envelope_diff(fits, lo, hi, "total", 1))
        add(text, combine(direction(mp, sp, sign), direction(mc, sc, sign)) if n else NODATA,
            f"{hi} − {lo}: Δφ {pm(mp, sp, n, 1, '°')}; Δc {pm(mc, sc, n, 1e-6, ' MPa')}")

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
            combine(direction(de[0], de[1], -1), direction(dt[0], dt[1], -1)) if de[2] else NODATA,
            f"Δφ' {pm(*de, 1, '°')}; Δφ {pm(*dt, 1, '°')}")
    else:
        add("§6.3 φ' and φ fall from S_Hb = 0 to 25 %", NODATA, "needs envelopes at S_Hb = 0 and 25 %")
    def envelope_rise(conds, kind, which, text, manuscript, missing, name, scale, unit):
        # an envelope parameter rising from the first to the last of `conds`, paired per sample
        if len(conds) < 2:
            add(text, NODATA, missing)
            return
        d = mean_se(envelope_diff(fits, conds[0], conds[-1], kind, which))
        add(f"{text} ({manuscript})", direction(d[0], d[1], +1) if d[2] else NODATA,
            f"{name}({conds[-1]}) − {name}({conds[0]}): {pm(*d, scale, unit)}")

    envelope_rise([k for k in sat if ens.info[k]["S_Hb"] >= 0.25 - 1e-9], "effective", 0,
                  "§6.3 φ' rises again from S_Hb = 25 to 50 %", "[M]: to about 23°",
                  "needs envelopes at 2 saturations ≥ 25 %", "φ'", 1, "°")
    envelope_rise(sat, "total", 1, "§6.3 total cohesion rises with S_Hb", "[M]: from 0 to about 1.5 MPa",
                  "fewer than 2 envelopes", "c", 1e-6, " MPa")
    sr = fits.get("santamarina_ruppel", {})
    if "c" in sr:
        se = sr.get("se_c")
        se = se if se is not None else math.nan
        add("§6.3 the saturation exponent of eq. 30 is near 1.15 (0.9–1.4; weaker than the THF tests' 2)",
            band(sr["c"], se, 0.9, 1.4), f"c = {sr['c']:.3g} ± {se:.2g} ({sr.get('uncertainty', 'regression')})")
    else:
        add("§6.3 the saturation exponent of eq. 30 is near 1.15", NODATA, sr.get("error", "not fitted"))
    # laboratory CU tests on hydrate-bearing sand (e.g. Wei et al. 2022): A at failure falls as S_h rises
    lo, hi = series_ends(ens, "saturation", "S_Hb")
    text = "lab: Skempton's A at failure falls as S_Hb rises (Wei et al. 2022; not in [M])"
    if lo is None:
        add(text, NODATA, "fewer than 2 conditions in the saturation series")
    else:
        d = mean_se(ens.paired_rel(lo, hi, "skempton_A_at_peak", relative=False))
        add(text, direction(d[0], d[1], -1) if d[2] else NODATA, f"A({hi}) − A({lo}): {pm(*d)}")
    return out
