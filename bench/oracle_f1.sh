#!/usr/bin/env bash
# The average F1 of an ideal discovery from the candidates the generator makes: one correct
# model per ground-truth object holding every pure candidate of it (precision 1 at every
# threshold), averaged over the P-R curve's thresholds as `lrod eval` does (every distinct
# cluster size >= 2). Not a strict bound (a run's own thresholds fall elsewhere), but what the
# metric gives perfect clustering of these candidates: how far below 1 the stream's uneven
# numbers of views per object keep it.
#
#   bench/oracle_f1.sh DATASET_URI [lrod run arguments]
#   bench/oracle_f1.sh 'sim:kitchen?minutes=2&seed=1'
#
# Runs `lrod run` into a temporary store (for its kept frames and `lrod eval`'s ground-truth
# objects and score), then the candidate generator on those frames (bench/candidate_diag, with
# the generator's default options: pass no arguments that change the candidates).
# Needs build/dev and jq.
set -euo pipefail
LROD=${LROD:-build/dev/client/lrod}
DIAG=${DIAG:-build/dev/bench/candidate_diag}
URI=$1
shift
WORK=$(mktemp -d /tmp/lrod-oracle.XXXXXX)
trap 'rm -rf "$WORK"' EXIT

"$LROD" run "$URI" --data-dir "$WORK/store" --export "$WORK/export" "$@" > /dev/null
"$LROD" eval --gt "$URI" --data-dir "$WORK/store" --json > "$WORK/eval.json"
jq -r '.per_object[] | select(.counts_for_recall) | .id' "$WORK/eval.json" > "$WORK/gt.txt"
jq -r '.frames[].index' "$WORK/export/catalog.json" > "$WORK/kept.txt"
"$DIAG" "$URI" "$WORK/kept.txt" > "$WORK/candidates.tsv" 2>/dev/null
awk -F'\t' -v gtfile="$WORK/gt.txt" '
  BEGIN { while ((getline id < gtfile) > 0) { gt[id] = 1; n_gt++ } }
  NR > 1 && ($14 in gt) && $15 > 0.8 { pure[$14]++ }
  END {
    for (id in gt) { size = pure[id] + 0; sizes[id] = size; if (size >= 2) thresholds[size] = 1 }
    count = 0; total = 0
    for (t in thresholds) {
      hit = 0; for (id in sizes) if (sizes[id] >= t + 0) hit++
      r = hit / n_gt; total += 2 * r / (1 + r); count++
    }
    printf "ground-truth objects %d, thresholds %d, oracle average F1 %.3f\n", n_gt, count, count ? total / count : 0
  }' "$WORK/candidates.tsv"
echo "lrod run's own average F1 $(jq '.avg_f1 * 1000 | round / 1000' "$WORK/eval.json")"
