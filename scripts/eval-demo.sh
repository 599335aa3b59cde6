#!/usr/bin/env bash
# The filter comparison of docs/results.md: demo-01.aedat4 (real DAVIS346) with 5 Hz/pixel injected shot
# noise, every classical filter through `evdenoise eval` (the paper's balanced protocol), and the
# ROC and SR/NR charts copied into docs/img/.
# Usage: scripts/eval-demo.sh [OUT_DIR (default out/eval-demo-01)] [extra eval options, e.g. --model FILE]
# Needs build/app/evdenoise (scripts/run.sh or scripts/build.sh build) and ../shared/data.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/eval-demo-01}
shift || true
cli=build/app/evdenoise
mkdir -p "$out" docs/img
"$cli" inject ../shared/data/emlb-demo-davis346/demo-01.aedat4 "$out/demo-01-shot5.h5" --shot-rate 5 --seed 1
"$cli" eval "$out/demo-01-shot5.h5" --filters all --protocol balanced --out "$out" "$@" | tee "$out/eval.txt"
cp "$out/roc.png" docs/img/eval-demo-01-roc.png
cp "$out/sr_nr.png" docs/img/eval-demo-01-sr-nr.png
echo "eval-demo: tables in $out/eval.txt, charts in docs/img/eval-demo-01-{roc,sr-nr}.png"
