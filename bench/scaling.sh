#!/usr/bin/env bash
# Issue 4's scaling targets: time per doubling of the stream (at most 2.1x) and peak memory
# (flat). Runs `lrod run` on the kitchen preset for each length, one at a time, samples the
# process's resident memory every 5 s, and prints one markdown row per length. Extra arguments
# go to `lrod run`.
#
#   bench/scaling.sh "10 20 40" [SEED] [lrod run args]
#   LROD=build/release/client/lrod SCALING_WORK=/tmp/s bench/scaling.sh "2 4"
#
# Columns: frames read / kept, partial models / objects, seconds (total, then ingest,
# candidates, local, global; candidates and local summed over the worker threads), the ratio to
# the previous row's total, peak RSS (the kernel's VmHWM), the largest sample before the global
# step began (from the coordinator's log line "global step begins") and the store's size on disk.
# Each store is deleted once measured (10 + 20 + 40 minutes write about 25 GB); set
# SCALING_KEEP=1 to keep them. The JSON summary, log and RSS samples stay in SCALING_WORK.
set -euo pipefail

LROD=${LROD:-build/dev/client/lrod}
LENGTHS=${1:-"10 20 40"}
SEED=${2:-1}
shift $(( $# >= 2 ? 2 : $# ))
WORK=${SCALING_WORK:-$(mktemp -d /tmp/lrod-scaling.XXXXXX)}
mkdir -p "$WORK"
command -v jq >/dev/null || { echo "scaling.sh: jq is missing (scripts/setup installs it)" >&2; exit 2; }
[[ -x "$LROD" ]] || { echo "scaling.sh: no lrod binary at $LROD (set LROD)" >&2; exit 2; }

echo "| minutes | frames read / kept | partial models / objects | total s (ingest / candidates / local / global) | per doubling | peak RSS GB | before global GB | store |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- |"
previous=""
for minutes in $LENGTHS; do
  dir="$WORK/kitchen-$minutes-$SEED"
  rm -rf "$dir"
  uri="sim:kitchen?minutes=${minutes}&seed=${SEED}"
  "$LROD" run "$uri" --data-dir "$dir" --json --verbose "$@" > "$dir.run.json" 2> "$dir.log" &
  pid=$!
  peak_kb=0
  before_global_kb=0
  : > "$dir.rss"
  while kill -0 "$pid" 2>/dev/null; do
    rss=$(awk '$1 == "VmRSS:" { print $2 }' /proc/$pid/status 2>/dev/null || true)
    hwm=$(awk '$1 == "VmHWM:" { print $2 }' /proc/$pid/status 2>/dev/null || true)
    if [[ -n "$rss" ]]; then
      echo "$(date +%s) $rss" >> "$dir.rss"
      [[ -n "$hwm" && "$hwm" -gt "$peak_kb" ]] && peak_kb=$hwm
      if ! grep -q "global step begins" "$dir.log" 2>/dev/null && [[ "$rss" -gt "$before_global_kb" ]]; then
        before_global_kb=$rss
      fi
    fi
    sleep 5
  done
  wait "$pid"
  row=$(jq -r --arg m "$minutes" '
    def f1: . * 10 | round / 10 | tostring;
    "| \($m) | \(.frames_read) / \(.frames_kept) | \(.partial_models) / \(.objects) | " +
    "\(.seconds.total | f1) (\(.seconds.ingest | f1) / \(.seconds.candidates | f1) / " +
    "\(.seconds.local | f1) / \(.seconds.global | f1))"' "$dir.run.json")
  total=$(jq .seconds.total "$dir.run.json")
  ratio=""
  [[ -n "$previous" ]] && ratio=$(awk -v a="$total" -v b="$previous" 'BEGIN { printf "%.2fx", a / b }')
  previous=$total
  gb() { awk -v k="$1" 'BEGIN { printf "%.2f", k / 1048576 }'; }
  echo "$row | $ratio | $(gb "$peak_kb") | $(gb "$before_global_kb") | $(du -sh "$dir" | cut -f1) |"
  [[ "${SCALING_KEEP:-0}" == 1 ]] || rm -rf "$dir"
done
