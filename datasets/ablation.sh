#!/usr/bin/env bash
# The paper's ablation (its supplementary table): Cases I-IV (0-3 encoder/decoder layers) x the
# 3Q/4Q/6Q/7Q quantity subsets, each trained and tested on the standard benchmark set, plus the
# polarity variant of each subset in Case III, and two wider variants of the best; reported as the paper does (TP, FP, TN, FN and
# accuracy on the train and the test split). Each training is `evdenoise train` with the shipped
# model's settings but for the Case and subset.
# Usage: datasets/ablation.sh [OUT_DIR (default out/datasets)] [EPOCHS (default 40)] [JOBS (default: cores)]
# Writes OUT_DIR/ablation/*.safetensors, *.log and OUT_DIR/ablation.md. Needs build/app/evdenoise
# built with libtorch; builds the benchmark set first when it is missing. Each training runs on one
# thread and is deterministic, so JOBS trainings side by side give the same table as one by one, and
# a training whose log is complete is not repeated (delete OUT_DIR/ablation to start afresh).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/datasets}
epochs=${2:-40}
jobs=${3:-$(nproc)}
cli=build/app/evdenoise
if [ ! -f "$out/benchmark.h5" ]; then datasets/benchmark-set.sh "$out"; fi
mkdir -p "$out/ablation"
table="$out/ablation.md"
cases=(I II III IV)
runs=()
for layers in 0 1 2 3; do
  for q in 3 4 6 7; do runs+=("$layers $q"); done
done
for q in 3 4 6 7; do runs+=("2 $q --polarity"); done
# Beyond the paper, on the best of those: a wider signature and transformer.
runs+=("2 7 --polarity --width 16" "2 7 --polarity --width 32")
name() { local n="$2q-$1l"; shift 2; for a in "$@"; do n+="-${a#--}"; done; echo "$n"; }       # 7q-2l-polarity-width-16
label() { local n="$2Q"; shift 2; for a in "$@"; do case $a in --*) n+=" + ${a#--}";; *) n+=" $a";; esac; done; echo "$n"; }
train() {  # layers quantities [extra trainer arguments]
  if grep -qs '^AUC' "$out/ablation/$(name "$@").log"; then  # finished in an earlier run: deterministic, so not repeated
    echo "[ablation] Case ${cases[$1]}, $(label "$@"): done before"
    return
  fi
  echo "[ablation] Case ${cases[$1]}, $(label "$@"): started $(date +%T)"
  "$cli" train --data "$out/benchmark.h5" --layers "$1" --quantities "$2" "${@:3}" --epochs "$epochs" --batch 256 --lr 0.001 --seed 1 \
    --patience 6 --dropout 0.1 --threads 1 --out "$out/ablation/$(name "$@").safetensors" > "$out/ablation/$(name "$@").log" 2>&1
  echo "[ablation] Case ${cases[$1]}, $(label "$@"): done $(date +%T)"
}
start=$(date +%s)
for r in "${runs[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n; done
  # shellcheck disable=SC2086
  train $r &
done
wait
{
  echo "| Case | quantities | train TP | train FP | train TN | train FN | train accuracy | test TP | test FP | test TN | test FN | test accuracy | test AUC | epochs (kept) |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
} > "$table"
for r in "${runs[@]}"; do
  # shellcheck disable=SC2086
  set -- $r
  log="$out/ablation/$(name "$@").log"
  # The two "all" rows: the train split, then the test split.
  row() { grep '^all ' "$log" | sed -n "$1p" | awk '{print $2" | "$3" | "$4" | "$5" | "$6}'; }
  auc=$(grep '^AUC' "$log" | tail -n 1 | awk '{print $4}')
  kept=$(grep -o 'kept epoch [0-9]* of [0-9]*' "$log" | tail -n 1 | awk '{print $3" of "$5}')
  echo "| ${cases[$1]} | $(label "$@") | $(row 1) | $(row 2) | $auc | ${kept:-?} |" >> "$table"
done
echo "[ablation] ${#runs[@]} trainings, $jobs at a time: $(( ($(date +%s) - start) / 60 )) min" | tee -a "$table"
cat "$table"
