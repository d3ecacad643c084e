#!/usr/bin/env bash
# Run a campaign (or anything that writes OUT/cases/<case>/summary.json) so that its finished cases
# outlive OUT: on a machine whose run folders do not last (a scratch file system that is purged, a
# session that ends), STORE is a folder that does (for this project's long programmes: a committed
# folder under docs/).
#   analysis/store_campaign.sh STORE OUT [--every SECONDS] [--no-series] -- COMMAND [ARG ...]
# Before COMMAND starts, every STORE/<case>/summary.json that OUT lacks is put back into
# OUT/cases/<case>/ (mhbs campaign keeps a case whose summary says completed), with its time series.
# While COMMAND runs (every 300 s by default) and when it ends, every finished case of OUT
# (summary.json status completed, not a link to another folder's case) is copied into STORE: its
# summary.json and its timeseries.csv, gzipped (what the fits, the findings and the report's figures
# read; --no-series: the summaries only, where nothing reads the series). Exits with COMMAND's status.
set -euo pipefail
usage() { echo "usage: $0 STORE OUT [--every SECONDS] [--no-series] -- COMMAND [ARG ...]" >&2; exit 2; }
[ $# -ge 4 ] || usage
store=$1 out=$2
shift 2
every=300 series=1
while [ $# -gt 0 ] && [ "$1" != "--" ]; do
  case "$1" in
    --every)
      [[ "${2:-}" =~ ^[1-9][0-9]*$ ]] || { echo "$0: --every takes a whole number of seconds, got '${2:-}'" >&2; exit 2; }
      every=$2; shift 2 ;;
    --no-series) series=0; shift ;;
    *) echo "$0: unknown option '$1'" >&2; usage ;;
  esac
done
[ "${1:-}" = "--" ] || usage
shift
[ $# -gt 0 ] || usage

restore() {
  local s c n=0
  for s in "$store"/*/summary.json; do
    [ -e "$s" ] || continue
    c=$(basename "$(dirname "$s")")
    [ -e "$out/cases/$c/summary.json" ] && continue
    mkdir -p "$out/cases/$c"
    [ -f "$store/$c/timeseries.csv.gz" ] && gunzip -c "$store/$c/timeseries.csv.gz" > "$out/cases/$c/timeseries.csv"
    cp "$s" "$out/cases/$c/summary.json" && n=$((n + 1))
  done
  [ $n -eq 0 ] || echo "$(date +%T) store_campaign: restored $n finished case(s) from $store" >&2
}
persist() {
  local s c n=0
  for s in "$out"/cases/*/summary.json; do
    [ -e "$s" ] || continue
    c=$(dirname "$s")
    [ -L "$c" ] && continue
    grep -q '"status": "completed"' "$s" || continue
    cmp -s "$s" "$store/${c##*/}/summary.json" && continue
    mkdir -p "$store/${c##*/}"
    [ $series -eq 1 ] && [ -f "$c/timeseries.csv" ] && gzip -9nc "$c/timeseries.csv" > "$store/${c##*/}/timeseries.csv.gz"
    cp "$s" "$store/${c##*/}/summary.json" && n=$((n + 1))
  done
  [ $n -eq 0 ] || echo "$(date +%T) store_campaign: stored $n finished case(s) in $store" >&2
}

mkdir -p "$store" "$out"
restore
"$@" &
pid=$!
trap 'kill -INT "$pid" 2>/dev/null || true' INT TERM  # the campaign stops its cases and keeps them
while kill -0 "$pid" 2>/dev/null; do
  for _ in $(seq "$every"); do kill -0 "$pid" 2>/dev/null || break; sleep 1; done
  persist
done
rc=0
wait "$pid" || rc=$?
persist
exit $rc
