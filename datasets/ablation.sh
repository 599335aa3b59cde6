#!/usr/bin/env bash
# The paper's ablation (its supplementary table): Cases I-IV (0-3 encoder/decoder layers) x the
# 3Q/4Q/6Q/7Q quantity subsets, each trained and tested on the standard benchmark set, plus the
# polarity variant of each subset in Case III; reported as the paper does (TP, FP, TN, FN and
# accuracy on the train and the test split). Each training is `evdenoise train` with the shipped
# model's settings but for the Case and subset.
# Usage: datasets/ablation.sh [OUT_DIR (default out/datasets)] [EPOCHS (default 40)]
# Writes OUT_DIR/ablation/*.safetensors, *.log and OUT_DIR/ablation.md. Needs build/app/evdenoise
# built with libtorch; builds the benchmark set first when it is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/datasets}
epochs=${2:-40}
cli=build/app/evdenoise
if [ ! -f "$out/benchmark.h5" ]; then datasets/benchmark-set.sh "$out"; fi
mkdir -p "$out/ablation"
table="$out/ablation.md"
{
  echo "| Case | quantities | train TP | train FP | train TN | train FN | train accuracy | test TP | test FP | test TN | test FN | test accuracy | test AUC |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
} > "$table"
cases=(I II III IV)
run() {  # layers quantities [--polarity]
  local polarity=${3:-}
  local name="$2q-$1l${polarity:+-p}"
  local log="$out/ablation/$name.log"
  echo "[ablation] Case ${cases[$1]}, $2Q${polarity:+ + polarity}"
  "$cli" train --data "$out/benchmark.h5" --layers "$1" --quantities "$2" $polarity --epochs "$epochs" --batch 256 --lr 0.001 --seed 1 \
    --patience 6 --dropout 0.1 --threads 1 --out "$out/ablation/$name.safetensors" > "$log"
  # The two "all" rows: the train split, then the test split.
  local train test auc
  train=$(grep '^all ' "$log" | sed -n 1p | awk '{print $2" | "$3" | "$4" | "$5" | "$6}')
  test=$(grep '^all ' "$log" | sed -n 2p | awk '{print $2" | "$3" | "$4" | "$5" | "$6}')
  auc=$(grep '^AUC' "$log" | tail -n 1 | awk '{print $4}')
  echo "| ${cases[$1]} | $2Q${polarity:+ + polarity} | $train | $test | $auc |" >> "$table"
}
for layers in 0 1 2 3; do
  for q in 3 4 6 7; do run "$layers" "$q"; done
done
for q in 3 4 6 7; do run 2 "$q" --polarity; done
cat "$table"
