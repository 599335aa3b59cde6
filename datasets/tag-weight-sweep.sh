#!/usr/bin/env bash
# How the shipped calibration's one emphasis was chosen, on the train split alone: the network's
# noise calibration (`evdenoise model calibrate --weigh-tags`) fitted with one tag's samples
# weighing 1, 1.25, 1.5 and 2 times another tag's; for each, the train split's accuracy per tag
# beside the best classical filter's accuracy there (its setting picked on the train split, from
# a datasets/compare-filters.sh report); the pick is the smallest factor at which the model is
# ahead in every tag. The test split plays no part. Seconds per factor.
# Usage: datasets/tag-weight-sweep.sh NETWORK REPORT [TAG (default 0.15lux)] [OUT_DIR (default out/datasets/tag-weight)]
#   NETWORK: the network alone (out/datasets/default-network.safetensors);
#   REPORT:  the output of `datasets/compare-filters.sh MODEL OUT train` (out/datasets/eval-default.txt);
#   the graph samples are OUT_DIR's parent's benchmark.h5, as for compare-filters.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
network=$1
report=$2
tag=${3:-0.15lux}
out=${4:-out/datasets/tag-weight}
data="$(dirname "$out")/benchmark.h5"
mkdir -p "$out"
# "group  filter, setting  where-tuned  accuracy  model": the filters' train-split accuracy per group.
filters="$out/filters-train.txt"
awk '/picked on the train split:/ {on = 1; getline; next} on && NF == 0 {on = 0} on {print $1, $(NF - 2)}' "$report" > "$filters"
[ -s "$filters" ] || { echo "tag-weight-sweep: $report has no table of filters picked on the train split" >&2; exit 1; }
pick=""
for factor in 1 1.25 1.5 2; do
  log="$out/calibrate-$factor.log"
  build/app/evdenoise model calibrate "$network" --data "$data" --weigh-tags --tag-weight "$tag=$factor" \
    --out "$out/calibrated-$factor.safetensors" > "$log"
  # The calibrated model's train split: the first table after "after, calibrated".
  verdict=$(awk '
    FNR == NR {filter[$1] = $2; next}
    /^after, calibrated/ {after = 1}
    after && /^train split/ {train = 1; next}
    train && /^AUC/ {exit}
    train && ($1 in filter) {
      model = $NF; sub(/%$/, "", model)
      ahead = model + 0 > filter[$1] + 0
      if (!ahead) behind = behind " " $1
      printf "  %-10s model %6.2f   best filter %6.2f   %s\n", $1, model, filter[$1], ahead ? "ahead" : "BEHIND" > "/dev/stderr"
    }
    END {print behind == "" ? "ahead everywhere" : "behind in" behind}' "$filters" "$log" 2>"$out/rows-$factor.txt")
  echo "$tag x$factor (train split): $verdict"
  cat "$out/rows-$factor.txt"
  if [ -z "$pick" ] && [ "$verdict" = "ahead everywhere" ]; then pick=$factor; fi
done
if [ -n "$pick" ]; then
  echo "pick: --tag-weight $tag=$pick (the smallest factor ahead of the best filter in every tag on the train split)"
else
  echo "pick: none of the factors is ahead of the best filter in every tag on the train split"
fi
