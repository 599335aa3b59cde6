#!/usr/bin/env bash
# Compares a model with every classical filter on the test split of the standard benchmark set:
# the filters at their documented settings and over a grid beyond them (STCF with squares from
# 3x3 to 9x9 and k from 1 to 20, Yang's density filter with radii 1-3 and densities 1-6), each
# with its dt swept 1/16 to 16 times (`evdenoise eval --dataset`).
# Usage: datasets/compare-filters.sh MODEL OUT_DIR [TUNE_ON: train (default) or scored]
#   train:  every filter's setting is picked on the train split, and scored on the test split,
#           as the model's weights are fitted on the train split (like for like);
#   scored: picked on the test samples themselves (an upper bound no user could reach).
# About 7 minutes on this 2-core VM. Needs build/app/evdenoise and OUT_DIR's benchmark.h5
# (datasets/benchmark-set.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
model=$1
out=$2
tune_on=${3:-train}
filters="yang,khodamoradi,liu:s=1,liu:s=2,nnb,baf,stcf,refractory,hotpixel"
for k in 1 3 4 5 6 8; do filters+=",stcf:k=$k,radius=1"; done
for k in 2 3 4 5 6 8 10; do filters+=",stcf:k=$k,radius=2"; done
for k in 4 6 8 10 12 16; do filters+=",stcf:k=$k,radius=3"; done
for k in 6 8 12 16 20; do filters+=",stcf:k=$k,radius=4"; done
for r in 1 2 3; do for d in 1 2 4 6; do filters+=",yang:radius=$r,density=$d"; done; done
build/app/evdenoise eval --dataset "$(dirname "$out")/benchmark.h5" --tune-on "$tune_on" --filters "$filters" --model "$model" --out "$out"
