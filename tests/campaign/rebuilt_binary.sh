#!/bin/bash
# A campaign whose mhbs binary is replaced on disk while it runs (a rebuild) starts no further
# case from the old process, says so, and exits as interrupted; the rerun continues with the new
# binary and keeps the finished cases.   usage: rebuilt_binary.sh <mhbs> <source dir> <work dir>
set -euo pipefail
mhbs=$1; src=$2; work=$3
rm -rf "$work"; mkdir -p "$work/bin"
cd "$src"
fail() { echo "FAIL: $*" >&2; exit 1; }
cp "$mhbs" "$work/bin/mhbs"
"$work/bin/mhbs" campaign configs/campaign_smoke.toml --output "$work/c" --jobs 1 > "$work/run1.log" 2>&1 &
pid=$!
for _ in $(seq 600); do  # until the first case has finished
  grep -q "campaign: done" "$work/run1.log" 2>/dev/null && break
  kill -0 $pid 2>/dev/null || break
  sleep 0.2
done
cp "$mhbs" "$work/bin/mhbs.new" && mv "$work/bin/mhbs.new" "$work/bin/mhbs"  # what a linker does: a new file
set +e; wait $pid; rc=$?; set -e
[ $rc -eq 130 ] || fail "the campaign exited $rc, expected 130 (interrupted): $(tail -5 "$work/run1.log")"
grep -q "was replaced on disk" "$work/run1.log" || fail "the campaign does not say the binary was replaced: $(tail -5 "$work/run1.log")"
n=$(grep -c "campaign: done" "$work/run1.log")
[ "$n" -ge 1 ] && [ "$n" -lt 4 ] || fail "$n cases finished before the stop, expected 1 to 3"
"$work/bin/mhbs" campaign configs/campaign_smoke.toml --output "$work/c" --jobs 1 > "$work/run2.log" 2>&1 || fail "rerun: $(tail -5 "$work/run2.log")"
grep -q "$n of 4 cases already finished; they are kept" "$work/run2.log" || fail "the rerun did not keep the finished cases: $(head -5 "$work/run2.log")"
echo "rebuilt binary: stopped after $n cases, resumed"
