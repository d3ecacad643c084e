#!/usr/bin/env bash
# analysis/dissociation/followup.py on the published rows alone (no run folder): the page and
# followup_cases.csv come out as committed, and --published-keys lists each published run once in
# the form followup.sh compares against its cases (SET MODE Q_MPa A K), so it does not run them again.
set -euo pipefail
src="$2"; work="$3"
py=$("$src/scripts/python-with-matplotlib") || { echo "FAIL: no python3 with matplotlib (install python3-matplotlib)"; exit 1; }
rm -rf "$work"; mkdir -p "$work/empty" "$work/pub"
pub="$src/docs/studies/dissociation"
"$py" "$src/analysis/dissociation/followup.py" "$work/empty" --study "$work/empty" --publish "$work/pub" > /dev/null
cmp "$pub/followup_cases.csv" "$work/pub/followup_cases.csv" || { echo "FAIL: followup_cases.csv changed"; exit 1; }
cmp "$pub/followup_results.md" "$work/pub/followup_results.md" || { echo "FAIL: followup_results.md changed"; exit 1; }
keys=$("$py" "$src/analysis/dissociation/followup.py" --published-keys)
rows=$(($(wc -l < "$pub/followup_cases.csv") - 1))
[ "$(sort -u <<< "$keys" | wc -l)" -eq "$rows" ] || { echo "FAIL: $rows published rows, keys:"; echo "$keys"; exit 1; }
grep -qvE '^F[123] (heating|depressurisation) [0-9.]+ [0-9.]+ [123]$' <<< "$keys" && { echo "FAIL: key format"; echo "$keys"; exit 1; }
"$py" "$src/analysis/dissociation/followup.py" 2> "$work/err" && { echo "FAIL: no folder accepted"; exit 1; }
grep -q "folder is required" "$work/err" || { echo "FAIL: message"; cat "$work/err"; exit 1; }
echo "followup: $rows published runs regenerate their page; each listed once for followup.sh"
