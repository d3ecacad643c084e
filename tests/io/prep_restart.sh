#!/usr/bin/env bash
# A sample preparation stopped and continued: after a layer (scene.stop_after_steps), at the
# boundary between two stages, and by Ctrl-C inside a layer (SIGINT at a known DEM step: it
# stops at the layer's end, exits 130); and a CU run whose missing sample was being prepared
# in its folder with the same config continues that preparation. Each writes the uninterrupted
# run's sample.ckpt byte for byte and the same void ratios.   usage: prep_restart.sh <mhbs> <src> <work>
set -euo pipefail
mhbs="$1"; src="$2"; work="$3"
cfg="$src/configs/sample_small.toml"
fail() { echo "FAIL: $*" >&2; exit 1; }
py=python3; /usr/bin/python3 -c 'import json' 2>/dev/null && py=/usr/bin/python3
rm -rf "$work"; mkdir -p "$work"
"$mhbs" -q run "$cfg" --output "$work/full"
same() {  # same RUN: sample.ckpt and the void ratios of the uninterrupted run
  cmp -s "$work/full/sample.ckpt" "$work/$1/sample.ckpt" || fail "$1: the restarted sample differs from the uninterrupted one"
  "$py" - "$work/full" "$work/$1" <<'PY' || fail "$1: the summaries differ"
import json, sys
a, b = (json.load(open(d + "/summary.json")) for d in sys.argv[1:3])
assert b["status"] == "completed", b["status"]
for k in ("void_ratio_compacted", "void_ratio", "dem_steps", "particles", "sample"):
    assert a[k] == b[k], (k, a[k], b[k])
PY
}
layer1=$("$py" -c "import json,sys; print(json.load(open(sys.argv[1]))['sample']['layers'][0]['steps'])" "$work/full/summary.json")

# 1. after the first of the two layers
"$mhbs" -q run "$cfg" --output "$work/layer" --set scene.stop_after_steps=1 2>"$work/layer.err" || true
grep -q '"stage": "generate"\|stage generate' "$work/layer/summary.json" || fail "not stopped in the generate stage: $(cat "$work/layer/summary.json")"
[ -f "$work/layer/checkpoint.ckpt" ] || fail "no checkpoint after the first layer"
[ ! -f "$work/layer/sample.ckpt" ] || fail "a stopped preparation wrote sample.ckpt"
"$mhbs" -q run "$cfg" --output "$work/layer" --restart
same layer

# 2. between the generate and compact stages (past layer 1's steps: the next check is the stage's end)
"$mhbs" -q run "$cfg" --output "$work/stage" --set scene.stop_after_steps=$((layer1 + 1)) 2>"$work/stage.err" || true
grep -q 'stage compact' "$work/stage/summary.json" || fail "not stopped at the compact stage: $(cat "$work/stage/summary.json")"
"$mhbs" -q run "$cfg" --output "$work/stage" --restart
same stage

# 3. Ctrl-C in the middle of the first layer: stops at its end, exit 130
rc=0
MHBS_TEST_SIGINT_AFTER_STEPS=$((layer1 / 2)) "$mhbs" -q run "$cfg" --output "$work/sigint" 2>"$work/sigint.err" || rc=$?
[ "$rc" -eq 130 ] || fail "exit code $rc after SIGINT, expected 130: $(cat "$work/sigint.err")"
grep -q 'interrupted by SIGINT' "$work/sigint/summary.json" || fail "the summary does not say where it stopped"
"$mhbs" -q run "$cfg" --output "$work/sigint" --restart
same sigint
# 4. a CU run whose sample is missing continues the preparation stopped there (same config)
MHBS_TEST_SIGINT_AFTER_STEPS=$((layer1 / 2)) "$mhbs" -q run "$cfg" --output "$work/auto" 2>/dev/null && fail "the SIGINT did not stop the preparation"
"$mhbs" run "$src/configs/cu_reference.toml" --output "$work/cu" --set "sample.checkpoint=\"$work/auto/sample.ckpt\"" \
  --set "sample.prepare=\"$cfg\"" --set 'fluid.cells=[3, 6]' --set scene.stop_after_steps=1 > "$work/cu.out" 2>&1 || true
grep -q "continuing its stopped preparation" "$work/cu.out" || fail "the CU run did not continue the stopped preparation: $(cat "$work/cu.out")"
grep -q '"status": "stopped"' "$work/cu/summary.json" || fail "the CU run did not reach its first checkpoint: $(cat "$work/cu.out")"
same auto
echo "ok: stopped after a layer, between stages and by SIGINT at step $((layer1 / 2)); each restart, and a CU run's, gave the same sample.ckpt"
