#!/usr/bin/env bash
# Rewrite the golden regression files (tests/regression/golden/) from the current build, on
# purpose: when the physics (or an output) changed deliberately. Commit them with a message
# that says what changed and why.   usage: tests/regression/regenerate.sh [case ...]
set -euo pipefail
cd "$(dirname "$0")/../.."
cmake --build build --target mhbs mhbs_regression_tests
filter=()
if [ $# -gt 0 ]; then filter=(--test-case="$(IFS=,; echo "$*")"); fi
MHBS_REGENERATE=1 build/tests/mhbs_regression_tests "${filter[@]}"
git status --short tests/regression/golden
