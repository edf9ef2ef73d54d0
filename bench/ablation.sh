#!/usr/bin/env bash
# Ablation of the local expression (paper Fig. 5c) on the simulated kitchen and office: the full
# Θlocal (Eq. 7), Θlocal with each constraint removed in turn, and the `visual` baseline. For each
# run: `lrod run`, then `lrod eval`, and one markdown table row.
#
#   bench/ablation.sh [KITCHEN_MINUTES [OFFICE_MINUTES [SEEDS]]]     defaults: 2 4 "1"
#   LROD=build/release/client/lrod bench/ablation.sh 2 4 "1 2 3"
#   ABLATION_PRESETS=kitchen bench/ablation.sh                         only the kitchen
#
# Columns: avg F1 (mean F1 over the P-R curve), recall at 90% precision (largest recall among
# the curve's points with precision >= 0.9; 0 when none reaches it), precision and recall with
# every model (cluster size >= the smallest), total seconds of `lrod run`, the seconds of its
# local steps spent building CSGs (`seconds.local_csg`, summed over threads: the work Θseq
# bounds, which the paper's 190x compares), and how many times app and shape3d were evaluated
# (local + global steps). Runs one at a time (it measures time).
set -euo pipefail

LROD=${LROD:-build/dev/client/lrod}
KITCHEN_MINUTES=${1:-2}
OFFICE_MINUTES=${2:-4}
SEEDS=${3:-1}
PRESETS=${ABLATION_PRESETS:-kitchen office}
WORK=${ABLATION_WORK:-$(mktemp -d /tmp/lrod-ablation.XXXXXX)}
mkdir -p "$WORK"

command -v jq >/dev/null || { echo "ablation.sh: jq is missing (scripts/setup installs it)" >&2; exit 2; }
[[ -x "$LROD" ]] || { echo "ablation.sh: no lrod binary at $LROD (set LROD)" >&2; exit 2; }

FULL=(motion seq support static size shape app shape3d)
# The full expression, then one without each constraint but motion (Θvisual keeps it too), then visual.
expressions() {
  local IFS='&'
  echo "full|$(join "${FULL[@]}")"
  for drop in seq support static size shape app shape3d; do
    local kept=()
    for c in "${FULL[@]}"; do [[ $c == "$drop" ]] || kept+=("$c"); done
    echo "no $drop|$(join "${kept[@]}")"
  done
  echo "visual|visual"
}
join() { local out=$1; shift; for c in "$@"; do out+=" & $c"; done; echo "$out"; }

echo "| stream | expression | avg F1 | recall at 90% precision | precision | recall | total s | local CSG s | app evaluations | shape3d evaluations |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for preset in $PRESETS; do
  minutes=$KITCHEN_MINUTES
  [[ $preset == office ]] && minutes=$OFFICE_MINUTES
  for seed in $SEEDS; do
    uri="sim:${preset}?minutes=${minutes}&seed=${seed}"
    while IFS='|' read -r label expr; do
      dir="$WORK/${preset}-${seed}-${label// /_}"
      rm -rf "$dir"
      "$LROD" run "$uri" --data-dir "$dir" --constraints "$expr" --json > "$dir.run.json"
      "$LROD" eval --gt "$uri" --data-dir "$dir" --json > "$dir.eval.json"
      jq -r -n --slurpfile run "$dir.run.json" --slurpfile ev "$dir.eval.json" \
        --arg stream "$preset ${minutes} min, seed $seed" --arg name "$label" '
        ($run[0]) as $r | ($ev[0]) as $e |
        def evals($c): ([$r.counters.local.edge[$c].evaluations // 0,
                            $r.counters.global.edge[$c].evaluations // 0] | add);
        def f3: . * 1000 | round / 1000 | tostring;
        ([$e.pr_curve[] | select(.precision >= 0.9) | .recall] | max // 0) as $r90 |
        "| \($stream) | \($name) | \($e.avg_f1 | f3) | \($r90 | f3) | \($e.precision | f3) | " +
        "\($e.recall | f3) | \($r.seconds.total * 10 | round / 10) | \($r.seconds.local_csg * 10 | round / 10) | " +
        "\(evals("app")) | \(evals("shape3d")) |"'
    done < <(expressions)
  done
done
echo
echo "load: $(uptime | sed 's/.*load average/load average/')"
