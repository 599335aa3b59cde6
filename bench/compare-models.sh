#!/usr/bin/env bash
# Two model files (or more) end to end, side by side: `evdenoise bench` (batch mode, 2 threads,
# median of 3 rounds) run for each file in turn, N times over, so that what a shared machine does
# to one run it does to its neighbours; prints every run and the mean per file.
# Usage: bench/compare-models.sh [-n N (default 4)] MODEL... [-- more `evdenoise bench` options]
# Needs build/app/evdenoise and jq; the recording is bench's default (../shared/data/.../demo-01.aedat4).
set -euo pipefail
cd "$(dirname "$0")/.."
n=4
if [ "${1:-}" = -n ]; then n=$2; shift 2; fi
models=()
while [ $# -gt 0 ] && [ "$1" != -- ]; do models+=("$1"); shift; done
[ "${1:-}" = -- ] && shift
[ ${#models[@]} -ge 1 ] || { echo "usage: $0 [-n N] MODEL... [-- bench options]" >&2; exit 2; }
json=$(mktemp --suffix .json)
trap 'rm -f "$json"' EXIT
for i in $(seq "$n"); do
  for m in "${models[@]}"; do
    build/app/evdenoise bench --model "$m" --repeat 3 --modes batch --thread-counts 2 --json "$json" "$@" >/dev/null 2>&1
    rate=$(jq -r '.results[0].events_per_s / 1e6' "$json")
    printf 'round %d  %s  %.2f M events/s\n' "$i" "$m" "$rate"
    echo "$m $rate" >>"$json.all"
  done
done
awk '{ s[$1] += $2; c[$1]++ } END { for (m in s) printf "mean  %s  %.2f M events/s over %d runs\n", m, s[m] / c[m], c[m] }' "$json.all"
rm -f "$json.all"
