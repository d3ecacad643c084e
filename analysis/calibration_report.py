#!/usr/bin/env python3
"""Report of a calibration (`mhbs calibrate`): figures and a self-contained report.html.

Reads <calibration>/calibration.json. Figures (PNG, also embedded in the HTML):
  misfit_history.png        the misfit and every continuous parameter per evaluation, by purpose
  predicted_vs_target.png   each target's residual (predicted - target over the combined
                            uncertainty) at the estimate, calibration and held-out targets apart

    python3 analysis/calibration_report.py runs/cal [-o runs/cal/report.html]
"""
import argparse
import base64
import html
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLOURS = {"search": "#1f77b4", "curvature": "#ff7f0e", "estimate": "#2ca02c", "prediction": "#d62728"}


def fail(msg):
    sys.exit(f"calibration_report.py: {msg}")


def num(x, fmt="{:.4g}"):
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else fmt.format(x)


def history_figure(cal, path):
    ev = cal["evaluations"]
    cont = [p for p in cal["parameters"] if "choices" not in p]
    fig, axes = plt.subplots(1 + len(cont), 1, figsize=(8, 2.2 * (1 + len(cont))), sharex=True, squeeze=False)
    axes = axes[:, 0]
    idx = list(range(1, len(ev) + 1))
    for purpose, colour in COLOURS.items():
        xs = [i for i, e in zip(idx, ev) if e.get("purpose") == purpose]
        if not xs:
            continue
        axes[0].semilogy(xs, [max(ev[i - 1]["misfit"], 1e-12) for i in xs], "o", color=colour, label=purpose, ms=5)
        for ax, p in zip(axes[1:], cont):
            ax.plot(xs, [ev[i - 1]["parameters"][p["name"]] for i in xs], "o", color=colour, ms=5)
    axes[0].set_ylabel("misfit χ²")
    axes[0].legend(fontsize=8, ncol=4)
    best = cal.get("best", {})
    for ax, p in zip(axes[1:], cont):
        v = best.get("parameters", {}).get(p["name"])
        s = best.get("standard_uncertainty", {}).get(p["name"])
        if v is not None:
            ax.axhline(v, color="k", lw=0.8)
            if s is not None and math.isfinite(s):
                ax.axhspan(v - 2 * s, v + 2 * s, color="k", alpha=0.08, lw=0)
        ax.set_ylim(p["min"], p["max"])
        ax.set_ylabel(p["name"] + (f" [{p['unit']}]" if p.get("unit") else ""))
    axes[-1].set_xlabel("evaluation")
    axes[0].set_title("misfit and parameters per evaluation (line: estimate, band: ± 2 standard uncertainties)",
                      fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def prediction_figure(cal, path):
    rows = cal["prediction"]["targets"]
    fig, ax = plt.subplots(figsize=(8, 0.32 * len(rows) + 1.2))
    ys = list(range(len(rows)))[::-1]
    for y, r in zip(ys, rows):
        res = r["residual"]
        colour = "#d62728" if r["held_out"] else "#1f77b4"
        if res is not None and math.isfinite(res):
            ax.barh(y, res, color=colour, alpha=0.8)
    ax.axvline(0, color="k", lw=0.8)
    for x in (-2, 2):
        ax.axvline(x, color="k", lw=0.6, ls=":")
    ax.set_yticks(ys)
    ax.set_yticklabels([r["target"] + (" (held out)" if r["held_out"] else "") for r in rows], fontsize=8)
    ax.set_xlabel("(predicted − target) / √(uncertainty² + SE²)")
    ax.set_title("at the estimate: blue calibration targets, red held-out ones (dotted: ± 2)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def img_tag(path, caption):
    with open(path, "rb") as f:
        data = base64.b64encode(f.read()).decode()
    return (f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")


def report_html(cal, figs):
    best = cal.get("best", {})
    pred = cal.get("prediction", {})
    p = [f"<h1>mhbs calibration: {html.escape(cal['calibration'])}</h1>",
         f"<p>Campaign {html.escape(cal['campaign'])}, optimiser {html.escape(cal['optimiser'])}, "
         f"{len(cal['evaluations'])} evaluations. Misfit: {html.escape(cal['misfit'])}.</p>",
         "<h2>Parameters</h2><table><tr><th>parameter</th><th>key</th><th>range</th><th>estimate</th>"
         "<th>standard uncertainty</th><th>best evaluated</th></tr>"]
    for q in cal["parameters"]:
        rng = " | ".join(q["choices"]) if "choices" in q else f"{q['min']:g} … {q['max']:g}" + (" (log)" if q["log"] else "")
        v = best.get("parameters", {}).get(q["name"])
        s = best.get("standard_uncertainty", {}).get(q["name"])
        b = best.get("best_evaluation_parameters", {}).get(q["name"])
        fmtv = (lambda x: html.escape(str(x))) if "choices" in q else num
        p.append(f"<tr><td>{html.escape(q['name'])}</td><td><code>{html.escape(q['key'])}</code></td><td>{rng}</td>"
                 f"<td>{fmtv(v)}</td><td>{num(s)}</td><td>{fmtv(b)}</td></tr>")
    p.append("</table>")
    p.append(f"<p>Estimate: evaluation {html.escape(str(best.get('evaluation')))} (misfit {num(best.get('misfit'))}); "
             f"best evaluated: {html.escape(str(best.get('best_evaluation')))} (misfit "
             f"{num(best.get('best_evaluation_misfit'))}); local linear model on {best.get('local_model_points', '–')} "
             f"evaluations, residual scatter {num(best.get('local_model_residual_scatter'))}, covariance scale "
             f"{num(best.get('covariance_scale'))}, {best.get('degrees_of_freedom', '–')} degrees of freedom.</p>")
    if best.get("uncertainty_method"):
        p.append(f"<p><small>{html.escape(best['uncertainty_method'])}</small></p>")
    p.append("<h2>Predicted against target</h2>")
    p.append(f"<p>Calibration targets: rms residual {num(pred.get('calibration_rms_residual'))}, mean |relative error| "
             f"{num(pred.get('calibration_mean_abs_relative_error'), '{:.2%}')}. <b>Held-out targets</b> (the "
             f"calibration's real score): rms residual {num(pred.get('held_out_rms_residual'))}, mean |relative "
             f"error| {num(pred.get('held_out_mean_abs_relative_error'), '{:.2%}')}.</p>")
    p.append("<table><tr><th>target</th><th>held out</th><th>target value</th><th>uncertainty</th><th>predicted</th>"
             "<th>SE</th><th>residual</th><th>relative error</th></tr>")
    for r in pred.get("targets", []):
        p.append(f"<tr><td>{html.escape(r['target'])}</td><td>{'yes' if r['held_out'] else ''}</td>"
                 f"<td>{num(r['value'])}</td><td>{num(r['uncertainty'])}</td><td>{num(r['predicted'])}</td>"
                 f"<td>{num(r['predicted_se'])}</td><td>{num(r['residual'], '{:+.2f}')}</td>"
                 f"<td>{num(r['relative_error'], '{:+.1%}')}</td></tr>")
    p.append("</table>")
    p.append("<h2>Searches</h2><table><tr><th>categorical choice</th><th>algorithm</th><th>evaluations</th>"
             "<th>ended</th></tr>")
    for s in cal.get("searches", []):
        p.append(f"<tr><td>{html.escape(json.dumps(s.get('combo')))}</td><td>{html.escape(str(s.get('algorithm', '–')))}"
                 f"</td><td>{s.get('evaluations', 1)}</td><td>{html.escape(str(s.get('result')))}</td></tr>")
    p.append("</table><h2>Figures</h2>")
    p.extend(img_tag(f, c) for f, c in figs)
    style = ("body{font-family:sans-serif;max-width:1200px;margin:2em auto;color:#222}"
             "table{border-collapse:collapse;margin:1em 0;font-size:13px}td,th{border:1px solid #bbb;padding:3px 7px}"
             "th{background:#eee}img{max-width:100%}figure{margin:1.5em 0}figcaption{font-size:13px;color:#555}")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>mhbs calibration report</title>"
            f"<style>{style}</style></head><body>\n" + "\n".join(p) + "\n</body></html>\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir")
    ap.add_argument("-o", "--output")
    a = ap.parse_args()
    path = os.path.join(a.dir, "calibration.json")
    if not os.path.exists(path):
        fail(f"{path} not found (run mhbs calibrate first)")
    cal = json.load(open(path))
    if cal.get("state") != "finished":
        fail(f"{path}: the calibration has not finished (rerun mhbs calibrate to continue it)")
    figs = [(os.path.join(a.dir, "misfit_history.png"), "Misfit and parameters per evaluation"),
            (os.path.join(a.dir, "predicted_vs_target.png"), "Residual of every target at the estimate")]
    history_figure(cal, figs[0][0])
    prediction_figure(cal, figs[1][0])
    out = a.output or os.path.join(a.dir, "report.html")
    with open(out, "w") as f:
        f.write(report_html(cal, figs))
    print(f"calibration_report.py: {out}")


if __name__ == "__main__":
    main()
