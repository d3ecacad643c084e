# The dissociation studies' samples and their one run (sourced by run.sh and followup.sh).
# prepare_samples: seeds 1-3 of configs/sample_prep.toml into $samples/sK (kept when there).
prepare_samples() {
  local k
  for k in 1 2 3; do
    [ -f "$samples/s$k/sample.ckpt" ] && continue
    echo "$(date +%T) preparing sample $k" >&2
    "$mhbs" -q run configs/sample_prep.toml --output "$samples/s$k" --force --set "sample.seed=$k" > "$out/prep_s$k.log" 2>&1
  done
}
# run_case, resumable: a finished run (summary.json status completed) is kept, a stopped one
# continues from its checkpoint.
#   run_case DIR MODE Q A K [--set key=value ...]
# DIR the run's folder, MODE the config's suffix (configs/dissociation_physical_MODE.toml), Q the
# held deviator [MPa], A the reacting-area factor, K the sample; env mhbs (the binary), samples.
run_case() {
  local dir=$1 mode=$2 q=$3 a=$4 k=$5
  shift 5
  if grep -q '"status": "completed"' "$dir/summary.json" 2>/dev/null; then return 0; fi
  local restart=(--force)
  [ -f "$dir/checkpoint.ckpt" ] && restart=(--restart)
  echo "$(date +%T) ${dir#"$out"/}" >&2
  mkdir -p "$(dirname "$dir")"
  "$mhbs" -q run "configs/dissociation_physical_$mode.toml" --output "$dir" "${restart[@]}" \
    --set "sample.checkpoint=\"$samples/s$k/sample.ckpt\"" --set "stages.hold.q_hold=\"$q MPa\"" \
    --set "stages.hold.reacting_area_factor=$a" --set 'scene.checkpoint_interval="5 min"' "$@" > "$dir.log" 2>&1 ||
    echo "$(date +%T) ${dir#"$out"/}: failed, see $dir.log" >&2
}
