#!/usr/bin/env python3
"""The dissociation study (docs/studies/dissociation/README.md) from its run folders
(analysis/dissociation/run.sh): time to failure t_f and the time t_50 at which half of the hydrate
is gone, per case and as mean ± SE over the samples; the regime at q_hold = 0.7 MPa from the
sensitivity S = d ln t_50 / d ln a to the kinetics; the checks. Writes results.md, cases.csv and
(with matplotlib) time_to_failure.png and histories.png.

    python3 analysis/dissociation/report.py runs/dissociation [--publish docs/studies/dissociation]

Pure python for the numbers; the figures need matplotlib (scripts/python-with-matplotlib).
"""
import argparse
import csv
import math
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
import findings as fd  # noqa: E402
import mhbs_run as mr  # noqa: E402
import plot_dissociation as pdis  # noqa: E402

MODES = ("heating", "depressurisation")
Q_LEVELS = (0.5, 0.7, 0.9, 1.1, 1.3)  # 1.1 and 1.3: sets H+ and D+ (README)
A_LEVELS = (0.01, 1.0, 100.0)
SAMPLES = (1, 2, 3)


def case_name(mode, q, a, k):
    return f"{mode}_q{q:g}_a{a:g}_s{k}"


def t_half(ts):
    """First time the hydrate fraction falls to 0.5, linearly interpolated [s]; NaN if never."""
    t, f = ts["t_s"], ts["hydrate_fraction_remaining"]
    for i in range(1, len(t)):
        if f[i] <= 0.5 < f[i - 1]:
            return t[i - 1] + (f[i - 1] - 0.5) / (f[i - 1] - f[i]) * (t[i] - t[i - 1])
    return math.nan


UNREACHABLE = re.compile(r"is above what the sample carries: q reached at most ([0-9.eE+-]+) Pa")


def unreachable_peak(folder):
    """The drained loading's peak q [Pa] of a run stopped because q_hold is above what the
    sample carries (README: reported as such), else None."""
    path = os.path.join(folder, "summary.json")
    if not os.path.exists(path):
        return None
    m = UNREACHABLE.search(mr.Run(folder).summary.get("error") or "")
    return float(m.group(1)) if m else None


def read_case(folder):
    """The case's numbers, or None when it has not completed."""
    if not os.path.exists(os.path.join(folder, "summary.json")):
        return None
    run = mr.Run(folder, "dissociation")
    if run.summary.get("status") != "completed":
        return None
    ts = run.csv("timeseries.csv", need=("t_s", "hydrate_fraction_remaining", "axial_strain_since_hold"))
    failed = bool(run.summary.get("failed"))
    return {
        "failed": failed,
        "t_f": run.get("failure_time_s") if failed else math.nan,
        "t_50": t_half(ts),
        "strain_final": run.get("axial_strain_final_since_hold"),
        "rate_final": run.get("axial_strain_rate_final_1_s"),
        "dissociated": run.get("hydrate_dissociated_fraction"),
        "energy": run.get("energy_imbalance_rel"),
        "methane": run.get("methane_imbalance_rel"),
        "wall": run.get("wall_time_s"),
        "ts": ts,
        "ok": run.get("energy_imbalance_rel") < 1e-10 and run.get("methane_imbalance_rel") < 1e-12,
    }


def fmt(x, scale=1.0, nd=3):
    return "—" if x is None or not math.isfinite(x) else f"{x * scale:.{nd}g}"


def regime(m, se, n):
    """The registered bands of S (README criterion 2) on the interval m ± t95(n) SE."""
    if n < 2 or not math.isfinite(se):
        return "not resolved"
    h = fd.t95(n) * se
    lo, hi = m - h, m + h
    if hi < -0.8:
        return "kinetics-limited"
    if lo >= -0.2 and hi <= 0.2:
        return "heat-limited"
    if lo > -0.8 and hi < -0.2:
        return "mixed"
    return "not resolved"


def regime_verdict(cases, mode, a0, a1, m, se, n):
    """Criterion 2's verdict on the pairs at q_hold = 0.7 MPa: the band of S once every sample has
    both runs, each passing the checks (criterion 3) and with a t_50; else what is missing."""
    pairs = [(cases.get((mode, 0.7, a0, k)), cases.get((mode, 0.7, a1, k))) for k in SAMPLES]
    done = sum(1 for c0, c1 in pairs if c0 and c1)
    if not any(c0 or c1 for c0, c1 in pairs):
        return "not run yet"
    if done < len(SAMPLES):
        return f"incomplete ({done} of {len(SAMPLES)} samples run)"
    bad = sum(1 for c0, c1 in pairs for c in (c0, c1) if not c["ok"])
    if bad:
        return f"not resolved ({bad} run{'s' if bad > 1 else ''} excluded by the checks)"
    return regime(m, se, n) if n == len(SAMPLES) else "not resolved (t_50 missing)"


def failure_rows(cases, beyond, levels, with_t50):
    """Criterion 1's table (a = 1): per stimulus and q_hold the runs passing the checks, how many
    failed, t_f (when all failed) and, with_t50, t_50 as mean ± SE, and each sample's end."""
    rows = []
    for mode in MODES:
        for q in levels:
            got = [cases.get((mode, q, 1.0, k)) for k in SAMPLES]
            done = [c for c in got if c and c["ok"]]
            nf = sum(1 for c in done if c["failed"])
            tf = fd.mean_se([c["t_f"] for c in done]) if done and nf == len(done) else (math.nan, math.nan, 0)
            peaks = [beyond.get((mode, q, k)) for k in SAMPLES]
            ends = [fmt(c["strain_final"], 100) + " %" if c else
                    f"not reached (peak q {fmt(p, 1e-6)} MPa)" if p is not None else "—" for c, p in zip(got, peaks)]
            row = [mode, f"{q:g}", f"{len(done)}/3", f"{nf}/{len(done)}",
                   fd.pm(tf[0], tf[1], tf[2], 1 / 3600, " h") if tf[2] else "—"]
            if with_t50:
                t50 = fd.mean_se([c["t_50"] for c in done])
                row.append(fd.pm(t50[0], t50[1], t50[2], 1 / 3600, " h") if t50[2] else "—")
            rows.append(row + [" / ".join(ends)])
    return rows


def failure_claims(valid, beyond, levels, modes=MODES):
    """Criterion 1's rows: the paired differences of t_f between adjacent levels of q_hold (a = 1),
    over the samples failing at both, and the verdict."""
    claims = []
    for mode in modes:
        for q0, q1 in zip(levels, levels[1:]):
            d = []
            for k in SAMPLES:
                c0, c1 = valid.get((mode, q0, 1.0, k)), valid.get((mode, q1, 1.0, k))
                if c0 and c1 and c0["failed"] and c1["failed"]:
                    d.append(c1["t_f"] - c0["t_f"])
            m, se, n = fd.mean_se(d)
            ran = any(valid.get((mode, q, 1.0, k)) or (mode, q, k) in beyond for q in (q0, q1) for k in SAMPLES)
            verdict = ("not run yet" if not ran else
                       "t_f falls with q_hold" if n >= 2 and m + fd.t95(n) * se < 0 else
                       "not resolved" if n >= 2 else
                       f"not applicable ({q1:g} MPa is above the drained strength of a sample)"
                       if any((mode, q1, k) in beyond for k in SAMPLES) else
                       "not applicable (a sample survives or is missing)")
            claims.append([mode, f"{q0:g} → {q1:g}", fd.pm(m, se, n, 1 / 3600, " h") if n else "—", verdict])
    return claims


def regime_rows(cases, valid, intervals, modes=MODES):
    """Criterion 2's rows at q_hold = 0.7 MPa: S = Δ ln t_50 / Δ ln a per sample over each interval
    (a0, a1), its mean ± SE, the hydrate gone by the end (descriptive) and the regime."""
    rows = []
    for mode in modes:
        for a0, a1 in intervals:
            S = []
            for k in SAMPLES:
                c0, c1 = valid.get((mode, 0.7, a0, k)), valid.get((mode, 0.7, a1, k))
                if c0 and c1 and math.isfinite(c0["t_50"]) and math.isfinite(c1["t_50"]):
                    S.append(math.log(c1["t_50"] / c0["t_50"]) / math.log(a1 / a0))
            m, se, n = fd.mean_se(S)
            gone = []  # descriptive, not the criterion: the hydrate gone by the end at each a
            for a in (a0, a1):
                g = fd.mean_se([c["dissociated"] for c in (cases.get((mode, 0.7, a, k)) for k in SAMPLES) if c])
                gone.append(fmt(g[0], 100, 3) + " %" if g[2] else "—")
            rows.append([mode, f"{a0:g} → {a1:g}", f"{n}/3", fd.pm(m, se, n) if n else "—", " / ".join(gone),
                         regime_verdict(cases, mode, a0, a1, m, se, n)])
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", help="the study's folder (analysis/dissociation/run.sh)")
    ap.add_argument("--publish", help="write results.md, cases.csv and the figures here")
    args = ap.parse_args()
    dest = args.publish or args.out
    os.makedirs(dest, exist_ok=True)
    cases = {}
    for mode in MODES:
        for q in Q_LEVELS:
            for a in A_LEVELS:
                for k in SAMPLES:
                    c = read_case(os.path.join(args.out, case_name(mode, q, a, k)))
                    if c:
                        cases[(mode, q, a, k)] = c
    planned = 2 * (len(Q_LEVELS) * 3 + 2 * 3)
    # the runs stopped before the hold (q_hold above what the sample carries): their peak q
    beyond = {(mode, q, k): p for mode in MODES for q in Q_LEVELS for k in SAMPLES
              if (p := unreachable_peak(os.path.join(args.out, case_name(mode, q, 1.0, k)))) is not None}
    beyond_strength = len(beyond)
    lines = ["# Time to failure under dissociation, on physical time: results", "",
             f"The registered design and its criteria: [README.md](README.md). {len(cases)} of {planned} runs "
             f"completed, {beyond_strength} stopped before the hold because q_hold is above what the sample "
             "carries; a missing run is shown as such.", ""]
    bad = [f"{case_name(*key)} (energy {c['energy']:.2g}, methane {c['methane']:.2g})"
           for key, c in sorted(cases.items()) if not c["ok"]]
    valid = {key: c for key, c in cases.items() if c["ok"]}  # criterion 3: the others are excluded
    lines += [f"**Checks** (energy < 1e-10, methane < 1e-12): "
              + (f"missed by {', '.join(bad)} (excluded)." if bad else "met by every completed run."), ""]
    with open(os.path.join(dest, "cases.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["mode", "q_hold_Pa", "reacting_area_factor", "sample", "failed", "failure_time_s", "t50_s",
                    "axial_strain_final_since_hold", "axial_strain_rate_final_1_s", "hydrate_dissociated_fraction",
                    "energy_imbalance_rel", "methane_imbalance_rel", "wall_time_s"])
        for (mode, q, a, k), c in sorted(cases.items()):
            w.writerow([mode, q * 1e6, a, k, int(c["failed"]), c["t_f"], c["t_50"], c["strain_final"], c["rate_final"],
                        c["dissociated"], c["energy"], c["methane"], c["wall"]])
    # criterion 1: t_f against q_hold
    rows = failure_rows(cases, beyond, Q_LEVELS, with_t50=True)
    lines += ["## Time to failure against q_hold (a = 1)", "",
              mr.md_table(["stimulus", "q_hold [MPa]", "runs", "failed", "t_f (mean ± SE)", "t_50 (mean ± SE)",
                           "axial strain since the hold at the end, s1 / s2 / s3"], rows)]
    claims = failure_claims(valid, beyond, Q_LEVELS)
    lines += ["", "Paired differences of t_f (criterion 1):", "",
              mr.md_table(["stimulus", "q_hold [MPa]", "Δt_f (mean ± SE)", "verdict"], claims)]
    # criterion 2: the regime
    rrows = regime_rows(cases, valid, ((0.01, 1.0), (1.0, 100.0)))
    lines += ["", "## Regime at q_hold = 0.7 MPa (criterion 2: S = Δ ln t_50 / Δ ln a)", "",
              mr.md_table(["stimulus", "a", "samples", "S (mean ± SE)",
                           "hydrate gone by the end (mean; descriptive)", "regime"], rrows)]
    urows = []
    for mode in ("heating_undrained", "depressurisation_undrained"):
        for k in SAMPLES:
            folder = os.path.join(args.out, case_name(mode, 0.7, 1.0, k))
            c = read_case(folder)
            if not c:
                continue
            s = mr.Run(folder).summary
            urows.append([mode, k, "failed" if c["failed"] else "survived", fmt(c["t_f"], 1 / 3600) + " h" if c["failed"] else "—",
                          s.get("failure_reason") or "—", fmt(s.get("pore_pressure_max_Pa", math.nan), 1e-6) + " MPa",
                          fmt(c["dissociated"], 100) + " %"])
    if urows:
        lines += ["", "## Sealed (set U, q_hold = 0.7 MPa; no criterion)", "",
                  mr.md_table(["stimulus", "sample", "outcome", "t_f", "reason", "max pore pressure", "dissociated"], urows)]
    lines += wall_time_note([c["wall"] for c in cases.values()], "two runs side by side")
    write_lines(os.path.join(dest, "results.md"), lines)
    figures(cases, dest)


def wall_time_note(walls, context):
    """The report's closing line on the runs' wall times [s] (none when no run has one)."""
    walls = sorted(w for w in walls if math.isfinite(w))
    if not walls:
        return []
    return ["", f"Wall time per run: median {walls[len(walls) // 2]:.0f} s ({walls[0]:.0f}–{walls[-1]:.0f} s; a run "
            f"resumed from a checkpoint counts only its last part, a run paused counts the pause), {context}."]


def write_lines(path, lines):
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    print(path)


def figures(cases, dest):
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print("(no figures: matplotlib is missing; scripts/python-with-matplotlib)")
        return
    plt = mr.pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, mode in zip(axes, MODES):
        for k in SAMPLES:
            xs, ys, xs_s = [], [], []
            for q in Q_LEVELS:
                c = cases.get((mode, q, 1.0, k))
                if not c:
                    continue
                (xs if c["failed"] else xs_s).append(q)
                if c["failed"]:
                    ys.append(c["t_f"] / 3600)
            ax.plot(xs, ys, "o-", label=f"sample {k}: failed")
            if xs_s:
                ax.plot(xs_s, [8.5] * len(xs_s), "^", mfc="none", label=f"sample {k}: survived 8.5 h")
        ax.set_title(mode)
        ax.set_xlabel("held deviator q_hold [MPa]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("time to failure [h]")
    axes[1].legend(fontsize=7)
    mr.save(fig, os.path.join(dest, "time_to_failure.png"))
    fig, axes = plt.subplots(4, 2, figsize=(10, 9), sharex="col")
    for j, mode in enumerate(MODES):
        for i, q in enumerate(Q_LEVELS):
            c = cases.get((mode, q, 1.0, 1))
            if c:
                pdis.plot(axes[:, j], c["ts"], f"q_hold {q:g} MPa", f"C{i}", first=i == 0)
        axes[0][j].set_title(f"{mode}, sample 1")
        pdis.label_axes(axes[:, j])
    axes[0][0].legend(fontsize=7)
    mr.save(fig, os.path.join(dest, "histories.png"))


if __name__ == "__main__":
    main()
