#!/usr/bin/env bash
# Latency from an event's arrival to its decision against the load, for the shipped model (block
# and shed) and for STCF (block): each measures its own capacity (unpaced, batch, 2 threads), then
# is paced at 25, 50, 90 and 150 % of it for SECONDS each. Prints one table per decider and writes
# out/latency/*.png (histograms) and *.json. Usage: bench/latency-vs-load.sh [SECONDS (default 10)] [RECORDING]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-10}
recording=${2:-../shared/data/emlb-demo-davis346/demo-01.aedat4}
out=out/latency
mkdir -p "$out"
cli=build/app/evdenoise
run() {
  local name=$1; shift
  echo "## $name"
  "$cli" bench "$recording" --load 25 50 90 150 --seconds "$seconds" --events 4000000 --repeat 3 --threads 2 \
    --json "$out/$name.json" --histogram "$out/$name.png" "$@" 2>/dev/null | grep -E '^(capacity|\|)'
  echo
}
echo "$(date -u +%Y-%m-%d), $(nproc) cores, $recording, $seconds s per load"
echo
run model-block --overload block
run model-shed --overload shed
run stcf-block --filter stcf --overload block
