#!/usr/bin/env bash
# Issue 5's memory target: the coordinator's resident memory does not grow with the number of
# frames stored. Ingests N one-minute kitchen streams (different seeds) into one coordinator and
# prints, after each, the kept frames stored so far, the store's size on disk and the
# coordinator's resident memory (VmRSS) and peak (VmHWM); then runs one job over the last
# stream and prints the memory again.
#
#   bench/coordinator_memory.sh [STREAMS] [MINUTES_PER_STREAM]
set -euo pipefail
streams=${1:-8}
minutes=${2:-1}
bin=${LROD_BIN_DIR:-build/dev}
lrod=$bin/client/lrod
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT

"$bin/coordinator/lrod-coordinator" --listen 127.0.0.1:0 --data-dir "$work/data" > "$work/coordinator.log" 2>&1 &
pid=$!
for _ in $(seq 200); do grep -q listening "$work/coordinator.log" && break; sleep 0.1; done
address=127.0.0.1:$(sed -n 's/.*listening on 127.0.0.1:\([0-9]*\).*/\1/p' "$work/coordinator.log" | head -1)
rss() { awk -v k="$1" '$1 == k":" { printf "%d", $2 / 1024 }' /proc/$pid/status; }

echo "| after | kept frames stored | store on disk | coordinator RSS MiB | peak RSS MiB |"
echo "| --- | --- | --- | --- | --- |"
echo "| start | 0 | $(du -sh "$work/data" | cut -f1) | $(rss VmRSS) | $(rss VmHWM) |"
kept=0
for s in $(seq 1 "$streams"); do
  k=$("$lrod" ingest --json --coordinator "$address" --stream "s$s" "sim:kitchen?minutes=$minutes&seed=$s" | jq .frames_kept)
  kept=$((kept + k))
  echo "| ingest $s | $kept | $(du -sh "$work/data" | cut -f1) | $(rss VmRSS) | $(rss VmHWM) |"
done
"$bin/worker/lrod-worker" --coordinator "$address" --threads 2 > "$work/worker.log" 2>&1 &
job=$("$lrod" submit --json --coordinator "$address" --streams "s$streams" | jq .job_id)
"$lrod" status --watch --json --coordinator "$address" "$job" > /dev/null
echo "| job over s$streams | $kept | $(du -sh "$work/data" | cut -f1) | $(rss VmRSS) | $(rss VmHWM) |"
kill -TERM $pid; wait $pid || true
