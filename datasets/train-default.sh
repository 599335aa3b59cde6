#!/usr/bin/env bash
# Retrains the shipped model (data/models/default.safetensors) from nothing: the standard
# benchmark set (datasets/benchmark-set.sh, about 3 min), then `evdenoise train` with the command
# stored in the model's metadata (7Q, 2+2 layers, polarity; about 4 min on one thread), then its
# noise calibration on the same train split, by the stream's noise rate and the events' support
# counts that the benchmark set's samples carry, the 0.15 lux samples weighing 1.25 times another
# tag's (`evdenoise model calibrate --weigh-tags --tag-weight 0.15lux=1.25`, seconds; the factor is
# the pick of datasets/tag-weight-sweep.sh),
# then the comparison with every classical filter, tuned on the train split, on the test split
# (datasets/compare-filters.sh, about 7 min).
# Usage: datasets/train-default.sh [OUT_DIR (default out/datasets)]
# Writes OUT_DIR/default-network.safetensors (the network alone), OUT_DIR/default.safetensors and
# OUT_DIR/eval-default/; copy default.safetensors into data/models/ to ship it. Needs
# build/app/evdenoise built with libtorch and ../shared/data.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/datasets}
cli=build/app/evdenoise
if [ ! -f "$out/benchmark.h5" ]; then datasets/benchmark-set.sh "$out"; fi
"$cli" train --data "$out/benchmark.h5" --quantities 7 --layers 2 --polarity --epochs 40 --batch 256 --lr 0.001 --seed 1 \
  --patience 6 --dropout 0.1 --threads 1 --out "$out/default-network.safetensors" | tee "$out/default-train.log"
"$cli" model calibrate "$out/default-network.safetensors" --data "$out/benchmark.h5" --weigh-tags --tag-weight 0.15lux=1.25 \
  --out "$out/default.safetensors" | tee "$out/default-calibrate.log"
datasets/compare-filters.sh "$out/default.safetensors" "$out/eval-default" train | tee "$out/eval-default.txt"
