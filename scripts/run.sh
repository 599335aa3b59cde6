#!/usr/bin/env bash
# The main job: installs what is missing, builds, and denoises a recording with evdenoise.
# Usage: scripts/run.sh [RECORDING [reader options, e.g. --geometry 346x260]]
# Without a recording it generates a labelled synthetic stream and works on that.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
echo "[run] building (build/)"
scripts/build.sh build -DEVD_BUILD_TESTS=OFF -DEVD_BUILD_BENCHMARKS=OFF | tail -n 1
cli=build/app/evdenoise
mkdir -p out
if [ $# -ge 1 ]; then
  input=$1
  shift
else
  input=out/demo.h5
  echo "[run] no recording given: evdenoise generate $input (346x260, 1 s, a bar under 2 Hz/pixel shot noise)"
  "$cli" generate "$input" --duration 1 --noise-rate 2
fi
echo "[run] evdenoise info $input $*"
"$cli" info "$input" "$@"
# No trained model ships yet (issue 6): the pipeline runs with random weights, so its
# decisions show the machinery and its speed, not denoising quality.
echo "[run] evdenoise model init out/random-7q-2l.safetensors (untrained: random weights)"
"$cli" model init --quantities 7 --layers 2 --seed 1 out/random-7q-2l.safetensors
echo "[run] evdenoise filter $input out/kept.aedat4 --model out/random-7q-2l.safetensors --decisions out/decisions.txt $*"
"$cli" filter "$input" out/kept.aedat4 --model out/random-7q-2l.safetensors --decisions out/decisions.txt "$@"
labels=""
if [ "$input" = out/demo.h5 ]; then labels="--labels"; fi
echo "[run] evdenoise render $input out/decisions.png --decisions out/decisions.txt $labels $*"
"$cli" render "$input" out/decisions.png --decisions out/decisions.txt $labels "$@"
