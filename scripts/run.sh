#!/usr/bin/env bash
# The main job: installs what is missing, builds, and denoises a recording with evdenoise.
# Usage: scripts/run.sh [RECORDING [reader options, e.g. --geometry 346x260]]
# Without a recording it simulates a labelled low-light scene and works on that, with the shipped
# model (data/models/default.safetensors).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
echo "[run] building (build/)"
scripts/build.sh build -DEVD_BUILD_TESTS=OFF -DEVD_BUILD_BENCHMARKS=OFF | tail -n 1
cli=build/app/evdenoise
mkdir -p out
labels=""
from=""
if [ $# -ge 1 ]; then
  input=$1
  shift
else
  input=out/low-light.h5
  echo "[run] no recording given: evdenoise simulate $input (346x260, 1 s of a textured scene moving at 5 lux, labelled)"
  "$cli" simulate "$input" --light 5 --duration 1 --seed 7 --frame-rate 0
  labels="--labels"
  from="--from 500"  # half a second in: past the first events, which have no history yet
fi
echo "[run] evdenoise info $input $*"
"$cli" info "$input" "$@"
# Without --model or --filter, filter uses the shipped model (data/models/default.safetensors).
echo "[run] evdenoise filter $input out/kept.aedat4 --decisions out/decisions.txt $*"
"$cli" filter "$input" out/kept.aedat4 --decisions out/decisions.txt "$@"
echo "[run] evdenoise render: out/before.png (the input${labels:+ by label}) and out/after.png (the decisions)"
"$cli" render "$input" out/before.png $from $labels "$@"
"$cli" render "$input" out/after.png $from --decisions out/decisions.txt $labels "$@"
echo "[run] done: out/kept.aedat4 (kept events), out/decisions.txt (one line per event), out/before.png, out/after.png"
