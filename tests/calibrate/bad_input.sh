#!/bin/bash
# Bad calibration files are refused before anything runs, with exit code 2 and a message naming
# the file's key: an unknown parameter key, empty or reversed bounds, a target without its
# uncertainty, a held-out condition the campaign does not have, an unknown quantity, tied keys
# without their factors or naming a key twice. Tied keys follow their parameter (the dry run's start).
#   usage: bad_input.sh <mhbs> <source dir> <work dir>
set -euo pipefail
mhbs=$1; src=$2; work=$3
rm -rf "$work"; mkdir -p "$work"
cd "$src"
fail() { echo "FAIL: $*" >&2; exit 1; }

good="$work/good.toml"
cat > "$good" <<'TOML'
[calibration]
campaign = "configs/calibration/smoke_campaign.toml"
held_out = ["S50"]
[parameters.strength_factor]
key = "dem.bonds.strength_factor"
min = 0.5
max = 2.0
[targets.peak]
condition = "S25"
confining_pressure = "1 MPa"
quantity = "peak_q_Pa"
value = 1.1e6
uncertainty = 5e4
TOML
"$mhbs" -q calibrate "$good" --dry-run --output "$work/good" > "$work/good.json" || fail "the good file is refused"
grep -q '"cases_per_evaluation": 4' "$work/good.json" || fail "the dry run does not list 4 cases per evaluation: $(cat "$work/good.json")"
grep -q '"estimated_wall_time_at_most_s"' "$work/good.json" || fail "the dry run gives no cost"
[ ! -e "$work/good" ] || fail "the dry run wrote its output folder"

# one case held out (not its condition): the evaluations run the others (S25 at 1 MPa, S50 at both: 3 x 2 samples)
sed 's/held_out = \["S50"\]/held_out = ["S25_2MPa"]/' "$good" > "$work/case.toml"
"$mhbs" -q calibrate "$work/case.toml" --dry-run --output "$work/case" > "$work/case.json" || fail "a held-out case is refused"
grep -q '"cases_per_evaluation": 6' "$work/case.json" && grep -q '"prediction_cases": 2' "$work/case.json" \
  && grep -q '"S25_2MPa"' "$work/case.json" || fail "a held-out case is not left out of the evaluations: $(cat "$work/case.json")"

# a categorical parameter (a switch): the search runs once per choice
{ cat "$good"; printf '[parameters.reading]\nkey = "dem.bonds.envelope_reading"\nchoices = ["A", "B"]\n'; } > "$work/cat.toml"
"$mhbs" -q calibrate "$work/cat.toml" --dry-run --output "$work/cat" > "$work/cat.json" || fail "the categorical file is refused"
grep -q '"categorical_combinations": 2' "$work/cat.json" || fail "two choices are not two searches: $(cat "$work/cat.json")"
grep -q '"evaluations_at_most": 62' "$work/cat.json" || fail "2 x 30 searches + 2 curvature evaluations expected: $(cat "$work/cat.json")"
sed 's/choices = \["A", "B"\]/choices = ["A", "C"]/' "$work/cat.toml" > "$work/cat_bad.toml"
if "$mhbs" -q calibrate "$work/cat_bad.toml" --dry-run > "$work/cat_bad.out" 2>&1; then fail "a choice the key does not accept was taken"; fi
grep -q "parameters.reading.key" "$work/cat_bad.out" || fail "the bad choice's error does not name the key: $(cat "$work/cat_bad.out")"

# expect <name> <sed expression> <text the message must hold>
expect() {
  sed "$2" "$good" > "$work/$1.toml"
  set +e
  "$mhbs" -q calibrate "$work/$1.toml" --dry-run > "$work/$1.out" 2>&1
  rc=$?
  set -e
  [ $rc -eq 2 ] || fail "$1: exit code $rc, expected 2: $(cat "$work/$1.out")"
  grep -qF -- "$3" "$work/$1.out" || fail "$1: the message does not say '$3': $(cat "$work/$1.out")"
  echo "ok $1: $(head -c 300 "$work/$1.out")"
}
expect unknown_key 's/dem.bonds.strength_factor/dem.bonds.strenght_factor/' "strenght_factor"
expect reversed 's/^max = 2.0/max = 0.4/' "min < max"
expect empty 's/^max = 2.0/max = 0.5/' "min < max"
expect no_uncertainty '/^uncertainty/d' "targets.peak.uncertainty"
expect held_out 's/held_out = \["S50"\]/held_out = ["S75"]/' "S75"
expect held_case 's/held_out = \["S50"\]/held_out = ["S25_3MPa"]/' "neither a condition nor a case"
expect quantity 's/peak_q_Pa/peak_p_Pa/' "targets.peak.quantity"
expect pressure 's/"1 MPa"/"3 MPa"/' "confining_pressure"
expect no_min '/^min = 0.5/d' "strength_factor.min"
expect log_zero 's/^min = 0.5/min = 0.0\nlog = true/' "log-scaled parameter needs min > 0"
expect start_out 's/^max = 2.0/max = 2.0\nstart = 3.0/' "strength_factor.start"
expect both 's/^max = 2.0/max = 2.0\nchoices = [1, 2]/' "choices or min/max"
expect tied_count 's/^max = 2.0/max = 2.0\ntied = ["dem.contact.friction", "dem.wall.friction"]\ntied_factors = [0.5]/' "1 factors for 2 tied keys"
expect tied_no_factors 's/^max = 2.0/max = 2.0\ntied = ["dem.contact.friction"]/' "strength_factor.tied_factors"
expect tied_twice 's/^max = 2.0/max = 2.0\ntied = ["dem.bonds.strength_factor"]\ntied_factors = [1.0]/' "already a parameter or a tied key"
expect tied_negative 's/^max = 2.0/max = 2.0\ntied = ["dem.contact.friction"]\ntied_factors = [-1.0]/' "strength_factor.tied_factors"
expect tied_bad_key 's/^max = 2.0/max = 2.0\ntied = ["dem.contact.fricton"]\ntied_factors = [0.5]/' "strength_factor.tied: with"

# tied keys follow their parameter: the good file's parameter made a stiffness with the shear and
# wall stiffnesses tied to it, at the start point (the geometric mean of 6e7 and 6e8 N/m)
sed -e 's/^\[parameters.strength_factor\]/[parameters.kn]/' -e 's/^key = "dem.bonds.strength_factor"/key = "dem.contact.normal_stiffness"/' \
    -e 's/^min = 0.5/min = 6e7/' \
    -e 's/^max = 2.0/max = 6e8\nlog = true\ntied = ["dem.contact.shear_stiffness", "dem.wall.normal_stiffness", "dem.wall.shear_stiffness"]\ntied_factors = [0.6666666666666666, 1.0, 0.6666666666666666]/' \
    "$good" > "$work/tied.toml"
"$mhbs" -q calibrate "$work/tied.toml" --dry-run --output "$work/tied" > "$work/tied.json" || fail "a parameter with tied keys is refused: $(cat "$work/tied.json")"
"${PYTHON:-python3}" - "$work/tied.json" <<'PY' || fail "the tied keys do not follow the parameter: $(cat "$work/tied.json")"
import json, math, sys
ov = dict(o.split("=", 1) for o in json.load(open(sys.argv[1]))["start_overrides"])
kn = float(ov["dem.contact.normal_stiffness"])
assert abs(kn / math.sqrt(6e7 * 6e8) - 1) < 1e-12, kn
assert abs(float(ov["dem.contact.shear_stiffness"]) / (kn * 2 / 3) - 1) < 1e-12, ov
assert float(ov["dem.wall.normal_stiffness"]) == kn, ov
assert abs(float(ov["dem.wall.shear_stiffness"]) / (kn * 2 / 3) - 1) < 1e-12, ov
PY
echo "bad calibration files refused"
