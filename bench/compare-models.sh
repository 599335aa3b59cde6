#!/usr/bin/env bash
# Model files (and, with -b, builds) end to end, side by side: `evdenoise bench` (batch mode,
# 2 threads, median of 3 rounds) for every build x model in turn, N times over, so that what a
# shared machine does to one run it does to its neighbours; prints every run, the mean of each,
# and each one's ratio to the first build x model within every round, with the median ratio.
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
      echo "$bin|$m $rate $i" >>"$all"
    done
  done
done
awk '{ s[$1] += $2; c[$1]++ } END { for (k in s) { split(k, p, "|"); printf "mean  %s  %s  %.2f M events/s over %d runs\n", p[1], p[2], s[k] / c[k], c[k] } }' "$all"
# Within a round the runs are neighbours in time, so their ratio is what the host's drift spares:
# each build x model against the first one run, per round, and the median of those ratios.
first=$(head -n 1 "$all" | cut -d' ' -f1)
awk -v first="$first" '
  { rate[$1, $3] = $2; if (!($1 in seen)) { seen[$1] = 1; order[++n] = $1 } if ($3 > rounds) rounds = $3 }
  END {
    for (j = 2; j <= n; ++j) {
      k = order[j]; m = 0; line = ""
      for (r = 1; r <= rounds; ++r) if (((k, r) in rate) && ((first, r) in rate) && rate[first, r] > 0) {
        x[++m] = rate[k, r] / rate[first, r]; line = line sprintf(" %.3f", x[m])
      }
      if (m == 0) continue
      for (a = 1; a <= m; ++a) for (b = a + 1; b <= m; ++b) if (x[b] < x[a]) { t = x[a]; x[a] = x[b]; x[b] = t }
      median = m % 2 ? x[(m + 1) / 2] : (x[m / 2] + x[m / 2 + 1]) / 2
      split(k, p, "|"); split(first, q, "|")
      printf "ratio  %s  %s  to  %s  %s, per round:%s; median %.3f\n", p[1], p[2], q[1], q[2], line, median
    }
  }' "$all"
