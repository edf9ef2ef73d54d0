#!/usr/bin/env bash
# Discovery quality over presets and seeds: `lrod run` then `lrod eval` for each, one markdown
# table row per run, and the mean avg F1 per preset. Extra arguments go to `lrod run`.
#
#   bench/quality.sh "kitchen:2 office:2" "1 2 3" [--global-constraints EXPR ...]
#   LROD=build/release/client/lrod QUALITY_WORK=/tmp/q bench/quality.sh "kitchen:2" "1"
#
# Each run's store stays in QUALITY_WORK beside its run and eval JSON (about 0.8 GB for 2
# minutes); QUALITY_KEEP_STORES=0 deletes it once evaluated.
#
# Columns as in ablation.sh: avg F1, recall at 90% precision, precision and recall with every
# model, models by category, the failing criterion of the invalid ones, and seconds.
set -euo pipefail

LROD=${LROD:-build/dev/client/lrod}
STREAMS=${1:-kitchen:2}
SEEDS=${2:-1}
shift $(( $# >= 2 ? 2 : $# ))
WORK=${QUALITY_WORK:-$(mktemp -d /tmp/lrod-quality.XXXXXX)}
mkdir -p "$WORK"

command -v jq >/dev/null || { echo "quality.sh: jq is missing (scripts/setup installs it)" >&2; exit 2; }
[[ -x "$LROD" ]] || { echo "quality.sh: no lrod binary at $LROD (set LROD)" >&2; exit 2; }

echo "| stream | avg F1 | recall at 90% precision | precision | recall | models (correct / valid / invalid) | invalid: cand. / group / 3D purity | seconds |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- |"
for stream in $STREAMS; do
  preset=${stream%%:*}
  minutes=${stream##*:}
  sum=0
  n=0
  for seed in $SEEDS; do
    uri="sim:${preset}?minutes=${minutes}&seed=${seed}"
    dir="$WORK/${preset}-${minutes}-${seed}"
    rm -rf "$dir"
    "$LROD" run "$uri" --data-dir "$dir" --json "$@" > "$dir.run.json"
    "$LROD" eval --gt "$uri" --data-dir "$dir" --json > "$dir.eval.json"
    if [[ "${QUALITY_KEEP_STORES:-1}" == 0 ]]; then rm -rf "$dir"; fi
    row=$(jq -r -n --slurpfile run "$dir.run.json" --slurpfile ev "$dir.eval.json" \
      --arg stream "$preset ${minutes} min, seed $seed" '
      ($run[0]) as $r | ($ev[0]) as $e |
      def f3: . * 1000 | round / 1000 | tostring;
      def failing($p): [$e.per_model[] | select(.category == "invalid" and (.reason | startswith($p)))] | length;
      ([$e.pr_curve[] | select(.precision >= 0.9) | .recall] | max // 0) as $r90 |
      "| \($stream) | \($e.avg_f1 | f3) | \($r90 | f3) | \($e.precision | f3) | \($e.recall | f3) | " +
      "\($e.models) (\($e.correct) / \($e.valid) / \($e.invalid)) | " +
      "\(failing("candidate")) / \(failing("group")) / \(failing("3D")) | \($r.seconds.total * 10 | round / 10) |"')
    echo "$row"
    sum=$(jq -n --argjson s "$sum" --slurpfile ev "$dir.eval.json" '$s + $ev[0].avg_f1')
    n=$((n + 1))
  done
  echo "| $preset ${minutes} min, mean of $n | $(jq -n --argjson s "$sum" --argjson n "$n" '$s / $n * 1000 | round / 1000') | | | | | | |"
done
