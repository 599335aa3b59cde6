#!/usr/bin/env bash
# Model files (and, with -b, builds) end to end, side by side: `evdenoise bench` (batch mode,
# 2 threads, median of 3 rounds) for every build x model in turn, N times over, so that what a
# shared machine does to one run it does to its neighbours; prints every run and the mean of each.
# Usage: bench/compare-models.sh [-n N (default 4)] [-b "BIN..." (default build/app/evdenoise)]
#          MODEL... [-- more `evdenoise bench` options]
#   e.g. a commit against the one before it: build both, then -b "old/build/app/evdenoise build/app/evdenoise".
# Needs jq; the recording is bench's default (../shared/data/emlb-demo-davis346/demo-01.aedat4).
set -euo pipefail
cd "$(dirname "$0")/.."
n=4
bins=build/app/evdenoise
while [ $# -gt 0 ]; do
  case $1 in
    -n) n=$2; shift 2 ;;
    -b) bins=$2; shift 2 ;;
    *) break ;;
  esac
done
models=()
while [ $# -gt 0 ] && [ "$1" != -- ]; do models+=("$1"); shift; done
[ "${1:-}" = -- ] && shift
[ ${#models[@]} -ge 1 ] || { echo "usage: $0 [-n N] [-b \"BIN...\"] MODEL... [-- bench options]" >&2; exit 2; }
json=$(mktemp --suffix .json)
all=$(mktemp)
trap 'rm -f "$json" "$all"' EXIT
for i in $(seq "$n"); do
  for bin in $bins; do
    for m in "${models[@]}"; do
      "$bin" bench --model "$m" --repeat 3 --modes batch --thread-counts 2 --json "$json" "$@" >/dev/null 2>&1
      rate=$(jq -r '.results[0].events_per_s / 1e6' "$json")
      printf 'round %d  %s  %s  %.2f M events/s\n' "$i" "$bin" "$m" "$rate"
      echo "$bin|$m $rate" >>"$all"
    done
  done
done
awk '{ s[$1] += $2; c[$1]++ } END { for (k in s) { split(k, p, "|"); printf "mean  %s  %s  %.2f M events/s over %d runs\n", p[1], p[2], s[k] / c[k], c[k] } }' "$all"
