#!/bin/bash
# The synthetic calibration check (docs/calibration/README.md §1, criteria committed before the
# run): the truth campaign at strength_factor 1.2, friction 0.6 on seeds 101-102 gives the
# targets; mhbs calibrate, on its own samples, must recover both within 2 reported standard
# uncertainties and predict the held-out condition at an rms residual <= 2. The calibration is
# interrupted during an evaluation and rerun (the same evaluations and estimate as its record),
# then rerun once more (everything replayed, nothing run); every recorded misfit is recomputed
# from its evaluation's fits.json; the report renders.   usage: synthetic.sh <mhbs> <source dir> <work dir>
set -euo pipefail
mhbs=$1; src=$2; work=$3
rm -rf "$work"; mkdir -p "$work"
cd "$src"
fail() { echo "FAIL: $*" >&2; exit 1; }
py=python3

"$mhbs" -q campaign configs/calibration/smoke_truth.toml --output "$work/truth" --jobs 2 > "$work/truth.log" 2>&1 \
  || fail "truth campaign: $(tail -5 "$work/truth.log")"
$py tests/calibrate/make_targets.py "$work/truth" tests/calibrate/smoke_header.toml "$work/cal.toml"
"$mhbs" calibrate "$work/cal.toml" --output "$work/cal" --jobs 2 --dry-run > "$work/dry.json" || fail "dry run"

# run 1: interrupted once its record holds 3 evaluations (SIGINT: the runner stops its cases)
"$mhbs" calibrate "$work/cal.toml" --output "$work/cal" --jobs 2 > "$work/run1.log" 2>&1 &
pid=$!
for _ in $(seq 600); do
  n=$($py -c "import json,sys; print(len(json.load(open(sys.argv[1]))['evaluations']))" "$work/cal/calibration.json" 2>/dev/null || echo 0)
  [ "$n" -ge 3 ] && break
  kill -0 $pid 2>/dev/null || break
  sleep 0.5
done
sleep 1.5  # into evaluation 4's cases
kill -INT $pid 2>/dev/null || true
set +e; wait $pid; rc=$?; set -e
[ $rc -eq 130 ] || fail "interrupted calibration exited $rc, expected 130: $(tail -5 "$work/run1.log")"
grep -q "interrupted after" "$work/run1.log" || fail "the interrupted run does not say where it stopped"
cp "$work/cal/calibration.json" "$work/record_after_interrupt.json"

# run 2: continues; run 3: replays everything
"$mhbs" calibrate "$work/cal.toml" --output "$work/cal" --jobs 2 > "$work/run2.log" 2>&1 || fail "resumed calibration: $(tail -5 "$work/run2.log")"
"$mhbs" calibrate "$work/cal.toml" --output "$work/cal" --jobs 2 > "$work/run3.log" 2>&1 || fail "replayed calibration: $(tail -5 "$work/run3.log")"
if grep -q "calibrate: evaluation e" "$work/run3.log"; then fail "the third run ran evaluations instead of replaying them"; fi
# a target changed under a finished record: refused (a replay would report the old answer)
sed '0,/^value = /s/^value = .*/value = 1.0e6/' "$work/cal.toml" > "$work/cal_changed.toml"
set +e; "$mhbs" -q calibrate "$work/cal_changed.toml" --output "$work/cal" > "$work/changed.log" 2>&1; rc=$?; set -e
[ $rc -eq 2 ] && grep -q "'targets' differs from the calibration recorded" "$work/changed.log" \
  || fail "a changed target was replayed under the old record (exit $rc): $(cat "$work/changed.log")"

$py - "$work" <<'PY'
import csv, json, math, sys
w = sys.argv[1]
cal = json.load(open(f"{w}/cal/calibration.json"))
first = json.load(open(f"{w}/record_after_interrupt.json"))
ev = cal["evaluations"]
assert cal["state"] == "finished", cal.get("state")
# the interrupted record is a prefix of the final one, bit for bit
for a, b in zip(first["evaluations"], ev):
    assert a == b, (a["name"], "changed after the restart")
assert len(first["evaluations"]) >= 3
# every misfit from its fits.json, independently: sum over calibration targets of
# ((mean - value) / sqrt(u^2 + se^2))^2
targets = {t["name"]: t for t in cal["targets"]}
for e in ev:
    f = json.load(open(f"{w}/cal/evaluations/{e['name']}/fits.json"))
    chi2 = 0.0
    for name, t in targets.items():
        if t["held_out"]:
            continue
        row = [c for c in f["case_means"] if c["condition"] == t["condition"]
               and abs(c["confining_pressure_eff_Pa"] - t["confining_pressure_eff_Pa"]) < 1]
        assert len(row) == 1, (e["name"], name)
        se = row[0].get(t["quantity"] + "_se") or 0.0
        chi2 += ((row[0][t["quantity"]] - t["value"]) / math.sqrt(t["uncertainty"] ** 2 + se ** 2)) ** 2
    assert abs(chi2 - e["misfit"]) <= 1e-12 * max(1.0, chi2), (e["name"], chi2, e["misfit"])
    # common random numbers: every evaluation on the calibration's own samples (seeds 3, 4)
    assert f["sample_seeds"] == [3, 4], (e["name"], f["sample_seeds"])
truth = {"strength_factor": 1.2, "friction": 0.6}
best = cal["best"]
print("estimate", best["parameters"], "+-", best["standard_uncertainty"], "misfit", best["misfit"])
for k, v in truth.items():
    s = best["standard_uncertainty"][k]
    assert s is not None and math.isfinite(s) and s > 0, (k, s)
    z = (best["parameters"][k] - v) / s
    print(f"  {k}: {best['parameters'][k]:.4f} +- {s:.4f}, truth {v}: {z:+.2f} sigma")
    assert abs(z) <= 2.0, f"{k} not recovered within 2 standard uncertainties ({z:+.2f})"
pr = cal["prediction"]
held = [r for r in pr["targets"] if r["held_out"]]
assert len(held) == 6 and all(r["predicted"] is not None for r in held), held
print(f"  held out: rms residual {pr['held_out_rms_residual']:.3f}, mean |relative error| "
      f"{pr['held_out_mean_abs_relative_error']:.3%}")
assert pr["held_out_rms_residual"] <= 2.0, pr["held_out_rms_residual"]
# the prediction reused the estimate's calibration cases (links), ran only the held-out ones
pe = ev[-1]
assert pe["purpose"] == "prediction" and pe["parameters"] == best["parameters"]
rows = list(csv.DictReader(open(f"{w}/cal/history.csv")))
assert len(rows) == len(ev) and rows[0]["evaluation"] == "e001", len(rows)
assert "S25_1MPa_peak_q_Pa_peak_q_Pa" in rows[0] and "strength_factor" in rows[0], list(rows[0])
p = list(csv.DictReader(open(f"{w}/cal/predictions.csv")))
assert len(p) == 12 and sum(r["held_out"] == "true" for r in p) == 6
print("ok")
PY

if "$src/scripts/python-with-matplotlib" >/dev/null; then
  [ -s "$work/cal/report.html" ] || fail "no report.html"
  set +e; "$src/analysis/check_report_render.sh" "$work/cal/report.html" "$work/report.png"; rc=$?; set -e
  if [ $rc -eq 77 ] && [ -z "${MHBS_REQUIRE_TEST_PACKAGES:-}" ]; then echo "no chromium: the render is not checked";
  elif [ $rc -ne 0 ]; then fail "report.html does not render"; fi
elif [ -n "${MHBS_REQUIRE_TEST_PACKAGES:-}" ]; then
  fail "no python3 with matplotlib"
fi
echo "synthetic calibration check passed"
