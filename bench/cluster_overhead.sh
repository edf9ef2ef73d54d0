#!/usr/bin/env bash
# Issue 5's overhead target: a loopback cluster of one coordinator and two single-threaded
# workers against the embedded `lrod run` (one worker with two slots) on the same stream and
# machine. Prints a markdown table: wall seconds of each, the ratio, and the coordinator's peak
# resident memory; checks that both give the same objects (centroids to the millimetre).
#
#   bench/cluster_overhead.sh [DATASET] [REPEATS]
#   LROD_BIN_DIR=build/release bench/cluster_overhead.sh 'sim:kitchen?minutes=2&seed=1' 3
set -euo pipefail
dataset=${1:-'sim:kitchen?minutes=2&seed=1'}
repeats=${2:-1}
bin=${LROD_BIN_DIR:-build/dev}
lrod=$bin/client/lrod
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$work"' EXIT

now() { date +%s.%N; }
objects_key() { jq -c '[.objects[] | {c: [.centroid[] | .*1000 | round], s: [.size[] | .*1000 | round], n: .candidates}]'; }

echo "| run | embedded s | cluster s (ingest + job) | cluster / embedded | coordinator peak RSS MiB | same objects |"
echo "| --- | --- | --- | --- | --- | --- |"
for r in $(seq 1 "$repeats"); do
  rm -rf "$work/e" "$work/c"
  t0=$(now)
  "$lrod" run "$dataset" --threads 2 --json --data-dir "$work/e" > "$work/e.json"
  t1=$(now)
  embedded=$(echo "$t1 - $t0" | bc)
  "$lrod" objects list --json --data-dir "$work/e" | objects_key > "$work/e.key"

  /usr/bin/time -f '%M' -o "$work/rss" "$bin/coordinator/lrod-coordinator" --listen 127.0.0.1:0 \
      --data-dir "$work/c" > "$work/coordinator.log" 2>&1 &
  coordinator=$!
  for _ in $(seq 200); do grep -q listening "$work/coordinator.log" && break; sleep 0.1; done
  port=$(sed -n 's/.*listening on 127.0.0.1:\([0-9]*\).*/\1/p' "$work/coordinator.log" | head -1)
  "$bin/worker/lrod-worker" --coordinator 127.0.0.1:$port --threads 1 > "$work/w1.log" 2>&1 &
  "$bin/worker/lrod-worker" --coordinator 127.0.0.1:$port --threads 1 > "$work/w2.log" 2>&1 &
  t0=$(now)
  "$lrod" ingest --json --coordinator 127.0.0.1:$port --stream bench "$dataset" > /dev/null
  job=$("$lrod" submit --json --coordinator 127.0.0.1:$port --streams bench | jq .job_id)
  "$lrod" status --watch --json --coordinator 127.0.0.1:$port "$job" > /dev/null
  t1=$(now)
  cluster=$(echo "$t1 - $t0" | bc)
  "$lrod" objects list --json --coordinator 127.0.0.1:$port | objects_key > "$work/c.key"
  # /usr/bin/time does not forward signals: stop its child, the coordinator.
  kill -TERM "$(pgrep -P $coordinator)"; wait $coordinator || true
  kill $(jobs -p) 2>/dev/null || true; wait 2>/dev/null || true
  rss=$(( $(cat "$work/rss" | tail -1) / 1024 ))
  same=$(cmp -s "$work/e.key" "$work/c.key" && echo yes || echo NO)
  printf "| %d | %.1f | %.1f | %.3f | %d | %s |\n" "$r" "$embedded" "$cluster" "$(echo "$cluster / $embedded" | bc -l)" "$rss" "$same"
done
