#!/usr/bin/env bash
# Rebuilds the project's standard benchmark set of graph samples (io/graph_dataset.hpp), the
# paper's way: five scenes per light level (simulated, square trajectory, seeds 1-5: different
# textures), plus the two real DAVIS346 recordings with injected shot noise at 1, 3, 5 and
# 10 Hz/pixel; 4000 real + 4000 noise events sampled from each stream, split 80/20 by seed.
# Usage: datasets/benchmark-set.sh [OUT_DIR (default out/datasets)] [SECONDS per scene (default 2)]
#          [NAME (default benchmark)] [more `dataset build` options, e.g. --N-max 16]
#        NAME --list: make the scenes and print them (SCENE@TAG, one per line) instead of building.
# Writes OUT_DIR/NAME.h5 (about 25 MB; not in git); the scenes in OUT_DIR/benchmark/ are made once
# (each is deterministic) and shared by every NAME. Needs build/app/evdenoise and ../shared/data.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/datasets}
seconds=${2:-2}
name=${3:-benchmark}
shift $(( $# < 3 ? $# : 3 ))
cli=build/app/evdenoise
data=../shared/data
mkdir -p "$out/benchmark"
scenes=()
for lux in 750 300 5 0.15; do
  for seed in 1 2 3 4 5; do
    f="$out/benchmark/sim-$lux-$seed.h5"
    [ -f "$f" ] || "$cli" simulate "$f" --light "$lux" --duration "$seconds" --seed "$seed" --frame-rate 0 | head -n 1 >&2
    scenes+=("$f@${lux}lux")
  done
done
for rec in emlb-demo-davis346/demo-01 aestream-davis346/davis; do
  for rate in 1 3 5 10; do
    f="$out/benchmark/$(basename "$rec")-shot$rate.h5"
    [ -f "$f" ] || "$cli" inject "$data/$rec.aedat4" "$f" --shot-rate "$rate" --seed "$rate" | head -n 1 >&2
    scenes+=("$f@shot${rate}hz")
  done
done
if [ "${1:-}" = --list ]; then
  printf '%s\n' "${scenes[@]}"
  exit 0
fi
"$cli" dataset build "$out/$name.h5" "${scenes[@]}" --per-class 4000 --train 0.8 --seed 1 "$@"
