#!/bin/bash
# A campaign rerun after its base config was edited (a key now reads another value) is refused,
# naming the key and both values: finishing it would mix two models in one table. A comment-only
# edit, or the edit undone, resumes.   usage: base_changed.sh <mhbs> <source dir> <work dir>
set -euo pipefail
mhbs=$(realpath "$1"); src=$(realpath "$2"); work=$(realpath -m "$3")
rm -rf "$work"; mkdir -p "$work"
cd "$src"
fail() { echo "FAIL: $*" >&2; exit 1; }
printf 'base = "%s/configs/cu_reference.toml"\n[dem.contact]\nfriction = 0.5\n' "$src" > "$work/base.toml"
sed -e "s|^base = \"configs/cu_reference.toml\"|base = \"$work/base.toml\"|" -e 's|confining_pressures = \["1 MPa", "2 MPa"\]|confining_pressures = ["1 MPa"]|' \
    -e '/^\[conditions.S50\]/,$d' configs/campaign_smoke.toml > "$work/c.toml"
"$mhbs" -q campaign "$work/c.toml" --output "$work/c" --no-fit || fail "first run"
[ -s "$work/c/base.resolved.toml" ] || fail "no base.resolved.toml kept"
printf '# a comment only\n' >> "$work/base.toml"
"$mhbs" -q campaign "$work/c.toml" --output "$work/c" --no-fit || fail "a comment-only edit was refused"
sed -i 's/^friction = 0.5/friction = 0.6/' "$work/base.toml"
set +e; "$mhbs" -q campaign "$work/c.toml" --output "$work/c" --no-fit > "$work/changed.log" 2>&1; rc=$?; set -e
[ $rc -eq 2 ] || fail "an edited base was accepted (exit $rc): $(cat "$work/changed.log")"
grep -q "dem.contact.friction = 0.6" "$work/changed.log" && grep -q "ran with 0.5" "$work/changed.log" \
  || fail "the refusal does not name the key and both values: $(cat "$work/changed.log")"
sed -i 's/^friction = 0.6/friction = 0.5/' "$work/base.toml"
"$mhbs" -q campaign "$work/c.toml" --output "$work/c" --no-fit || fail "the restored base was refused"
echo "edited base refused, restored base resumed: $(head -c 200 "$work/changed.log")"
