#!/usr/bin/env bash
# The paper's ablation (its supplementary table): Cases I-IV (0-3 encoder/decoder layers) x the
# 3Q/4Q/6Q/7Q quantity subsets, each trained and tested on the standard benchmark set, plus the
# polarity variant of each subset in Case III, and variants of the best beyond the paper; reported as the paper does (TP, FP, TN, FN and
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
# A run: the data set (OUT_DIR/NAME.h5), layers, quantities, then more trainer arguments.
runs=()
for layers in 0 1 2 3; do
  for q in 3 4 6 7; do runs+=("benchmark $layers $q"); done
done
for q in 3 4 6 7; do runs+=("benchmark 2 $q --polarity"); done
# Beyond the paper, on the best of those: a wider signature and transformer; every scene tag
# weighing the same in the loss; a longer graph (16 nodes) and a shorter volume (25 ms), which
# need their own graphs from the same scenes.
runs+=("benchmark 2 7 --polarity --width 16" "benchmark 2 7 --polarity --width 32" "benchmark 2 7 --polarity --weigh-tags"
       "benchmark 2 7 --polarity --width 16 --weigh-tags" "benchmark-n16 2 7 --polarity" "benchmark-n16 2 7 --polarity --weigh-tags"
       "benchmark-t25 2 7 --polarity")
[ -f "$out/benchmark-n16.h5" ] || datasets/benchmark-set.sh "$out" 2 benchmark-n16 --N-max 16
[ -f "$out/benchmark-t25.h5" ] || datasets/benchmark-set.sh "$out" 2 benchmark-t25 --T-us 25000
# 7q-2l-polarity-width-16 (+ -n16 for the benchmark-n16 data)
name() { local n="$3q-$2l"; local d=${1#benchmark}; shift 3; for a in "$@"; do n+="-${a#--}"; done; echo "$n$d"; }
label() {
  local n="$3Q"; local d=$1; shift 3
  for a in "$@"; do case $a in --*) n+=" + ${a#--}";; *) n+=" $a";; esac; done
  case $d in benchmark-n16) n+=", N_max 16";; benchmark-t25) n+=", T 25 ms";; esac
  echo "$n"
}
train() {  # data layers quantities [extra trainer arguments]
  local log what
  log="$out/ablation/$(name "$@").log"
  what="Case ${cases[$2]}, $(label "$@")"
  if grep -qs '^AUC' "$log"; then  # finished in an earlier run: deterministic, so not repeated
    echo "[ablation] $what: done before"
    return
  fi
  echo "[ablation] $what: started $(date +%T)"
  "$cli" train --data "$out/$1.h5" --layers "$2" --quantities "$3" "${@:4}" --epochs "$epochs" --batch 256 --lr 0.001 --seed 1 \
    --patience 6 --dropout 0.1 --threads 1 --out "${log%.log}.safetensors" > "$log" 2>&1
  echo "[ablation] $what: done $(date +%T)"
}
start=$(date +%s)
for r in "${runs[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n; done
  # shellcheck disable=SC2086
  train $r &
done
wait
# Beyond the paper, with no training: the best row's network with a noise calibration fitted as
# the shipped model's is (`evdenoise model calibrate --weigh-tags`), on the stream's noise rate
# alone (--rate-only), with the events' support counts as well, and with those and the dimmest
# light level's samples weighing 1.25 times another tag's (the shipped form; datasets/tag-weight-sweep.sh
# says how 1.25 was chosen on the train split): three rows.
for form in rate-only support-counts support-counts-0.15lux-x1.25; do
  calibrated="$out/ablation/7q-2l-polarity-noise-calibrated-$form.log"
  if ! grep -qs '^AUC' "$calibrated"; then
    extra=()
    [ "$form" = rate-only ] && extra=(--rate-only)
    [ "$form" = support-counts-0.15lux-x1.25 ] && extra=(--tag-weight 0.15lux=1.25)
    "$cli" model calibrate "$out/ablation/7q-2l-polarity.safetensors" --data "$out/benchmark.h5" --weigh-tags "${extra[@]}" \
      --out "${calibrated%.log}.safetensors" > "$calibrated"
  fi
  runs+=("benchmark 2 7 --polarity --noise-calibrated --$form")
done
# The paper's supplementary table (ED-KoGTL, another data set): train (test) accuracy per Case and subset.
declare -A paper=(
  [0-3]="77.59 (72.28)" [0-4]="78.21 (73.19)" [0-6]="78.72 (72.05)" [0-7]="77.77 (76.09)"
  [1-3]="77.72 (72.31)" [1-4]="67.76 (67.39)" [1-6]="75.80 (75.60)" [1-7]="77.07 (76.49)"
  [2-3]="79.65 (72.93)" [2-4]="79.95 (73.27)" [2-6]="56.47 (55.94)" [2-7]="82.33 (80.73)"
  [3-3]="70.83 (70.82)" [3-4]="78.06 (77.71)" [3-6]="74.15 (73.31)" [3-7]="74.33 (73.29)")
{
  echo "| Case | quantities | train TP | train FP | train TN | train FN | train accuracy | test TP | test FP | test TN | test FN | test accuracy | test AUC | epoch kept of run | paper: train (test) accuracy, % |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
} > "$table"
for r in "${runs[@]}"; do
  # shellcheck disable=SC2086
  set -- $r
  log="$out/ablation/$(name "$@").log"
  # The last two "all" rows: the train split, then the test split (a calibration's log has the
  # network's test split before them).
  row() { grep '^all ' "$log" | tail -n 2 | sed -n "$1p" | awk '{print $2" | "$3" | "$4" | "$5" | "$6}'; }
  auc=$(grep '^AUC' "$log" | tail -n 1 | awk '{print $4}')
  network_log="$log"
  [ "${4:-}" != --polarity ] || [ "${5:-}" != --noise-calibrated ] || network_log="$out/ablation/7q-2l-polarity.log"
  kept=$(grep -o 'kept epoch [0-9]* of [0-9]*' "$network_log" | tail -n 1 | awk '{print $3" of "$5}')
  quoted="-"
  if [ "$1" = benchmark ] && [ $# -eq 3 ]; then quoted=${paper[$2-$3]}; fi
  echo "| ${cases[$2]} | $(label "$@") | $(row 1) | $(row 2) | $auc | ${kept:-?} | $quoted |" >> "$table"
done
echo "[ablation] ${#runs[@]} rows, $jobs trainings at a time: $(( ($(date +%s) - start) / 60 )) min (rows done in an earlier run not repeated)"
cat "$table"
