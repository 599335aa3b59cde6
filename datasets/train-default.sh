#!/usr/bin/env bash
# Retrains the shipped model (data/models/default.safetensors) from nothing:
#   1. the diverse training set (datasets/diverse-set.sh: the benchmark set's scenes, the simulator
#      at six geometries and three densities, the training recordings with their own defect pixels
#      labelled noise, each with its own mix of shot, leak, hot-pixel and recorded sensor noise);
#   2. `evdenoise train` with the command stored in the model's metadata: 7Q, Case I (no
#      transformer), polarity, the stream inputs (noise and event rate, 9x9 support counts at nine
#      windows, pixel activity) as inputs of the network, with the graph signature joining them in
#      their first layer (--stream-graph): at most 200 epochs, stopping after 15 without a better
#      validation loss (about 4 min on one thread);
#   3. its decision at an adaptive operating point (`evdenoise model operating-point ... adaptive`):
#      a probe per 64 events, the cut adapting from the 32nd probe on (step 22), and a cost of
#      0.05 per logit for moving the cut from the fixed threshold of 0.5 (the best overall
#      accuracy on the benchmark set's train split among 0.5, 0.55, 0.6 and 0.65), times the
#      stream's share of noise, chosen on networks trained with one sensor left out
#      (docs/generalization.md, steps 5, 13, 19 and 22); and a hot-pixel memory after the cut (a pixel
#      with at least 40 of its events removed by the model over two bins of 524 ms, and at least
#      33 % of them, loses the rest: stages/hot_pixel_memory.hpp), chosen on long simulated
#      streams and looped training recordings (datasets/long-validation.sh; docs/generalization.md,
#      steps 18 and 20);
#   4. the standard benchmark set (datasets/benchmark-set.sh; the same samples as the diverse
#      set's first scenes) and the comparison with every classical filter on its test split
#      (datasets/compare-filters.sh, about 7 min).
# Usage: datasets/train-default.sh [OUT_DIR (default out/datasets)]
# Writes OUT_DIR/default-trained.safetensors (as trained), OUT_DIR/default.safetensors and
# OUT_DIR/eval-default/; copy default.safetensors into data/models/ to ship it. Needs
# build/app/evdenoise built with libtorch and ../shared/data.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/datasets}
cli=build/app/evdenoise
if [ ! -f "$out/diverse.h5" ]; then datasets/diverse-set.sh "$out"; fi
"$cli" train --data "$out/diverse.h5" --quantities 7 --layers 0 --polarity --stream-inputs --stream-graph --adaptive --epochs 200 --batch 256 \
  --lr 0.001 --seed 1 --patience 15 --dropout 0.1 --threads 1 --out "$out/default-trained.safetensors" | tee "$out/default-train.log"
"$cli" model operating-point "$out/default-trained.safetensors" adaptive --probe-every 64 --min-probes 32 --shift-cost 0.05 --shift-cost-by-noise --threshold 0.5 \
  --hot-memory-min 40 --hot-memory-bin-ms 524.288 --hot-memory-share 0.33 --out "$out/default.safetensors"
if [ ! -f "$out/benchmark.h5" ]; then datasets/benchmark-set.sh "$out"; fi
datasets/compare-filters.sh "$out/default.safetensors" "$out/eval-default" train | tee "$out/eval-default.txt"
