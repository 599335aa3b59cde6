#!/usr/bin/env bash
# Validation on long streams, from training data only: where hot pixels show what the short
# training recordings cannot. Those last 9 ms to 0.5 s, so a hot pixel in them has had a handful
# of events when it is scored, and what a model misses there are its first ones; a user's
# recording runs for seconds, and a hot pixel at 50-100 Hz inside a busy part of the scene is
# then missed late in its run (docs/generalization.md, step 18). Five simulated scenes of 4 s
# (seeds no training scene has: 128x128 fast over clutter, 240x180 and 320x240 medium, 640x480
# slow and medium), each with the three noise mixes of datasets/generalization.sh (hot pixels
# one per 5,000 pixels, 50-1000 Hz, each of a polarity of its own), the simulator's own labels
# kept. Every event scored (`evdenoise eval --protocol stream --warmup-ms 0`).
#
# LOOPED=1 scores instead three real training recordings played over and over to a few seconds
# (demo-01 8 times, `davis` 30 times, `evt2_sample` 40 times), with the same noise mixes: a real
# sensor's scene, denser and more textured than the simulator's, under hot pixels that have run
# for seconds (docs/generalization.md, step 20). Every event of a recording is labelled real but
# those of its own defect pixels, labelled noise and counted as hot pixels as in the training set
# (datasets/own-defects.sh; RELABEL_OWN_DEFECTS=0 keeps them real, as step 20 scored them).
#
# Usage: [LOOPED=1] [RELABEL_OWN_DEFECTS=0] datasets/long-validation.sh [OUT_DIR (default out/long-validation)] MODEL...
# Prints per stream and model: balanced accuracy in %, AUC, and the share of hot-pixel events
# removed; then each model's mean and lowest. About 4 minutes to make the streams once, then
# 2 minutes per model on this 2-core VM. Needs build/app/evdenoise and jq.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/long-validation}
shift
[ $# -ge 1 ] || { echo "usage: $0 [OUT_DIR] MODEL..." >&2; exit 2; }
cli=${EVDENOISE:-build/app/evdenoise}
mkdir -p "$out/scenes" "$out/streams" "$out/scored"

declare -A mixes=(
  [low]="--shot-rate 0.5 --leak-rate 0.1 --leak-jitter 0.1"
  [mid]="--shot-rate 2 --leak-rate 0.2 --leak-jitter 0.15"
  [high]="--shot-rate 6 --leak-rate 0.3 --leak-jitter 0.2"
)
# Each stream: the clean recording $1, then its three mixes as $2-MIX.h5 with hot pixels for a
# sensor of $3 x $4 pixels, and the recording's own defect pixels of the list $5 (if it exists)
# counted among them; the seeds count on from $seed.
streams=()
add_mixes() {
  local clean=$1 stem=$2 w=$3 h=$4 own=${5:-} mix f
  local hot=$(( w * h / 5000 > 3 ? w * h / 5000 : 3 ))
  for mix in low mid high; do
    seed=$((seed + 1))
    f="$stem-$mix.h5"
    if [ ! -f "$f" ]; then
      # shellcheck disable=SC2086
      "$cli" inject "$clean" "$f" ${mixes[$mix]} --rate-spread 0.5 --hot-pixels "$hot" --hot-rate 50 --hot-rate-max 1000 \
        --hot-fixed-polarity --seed "$seed" >/dev/null
      [ ! -f "$own" ] || tail -n +2 "$own" >>"$f.hot.csv"
    fi
    streams+=("$f")
  done
}
if [ "${LOOPED:-0}" = 1 ]; then
  seed=7100
  for rec in "emlb-demo-davis346/demo-01.aedat4 8" "aestream-davis346/davis.aedat4 30" "prophesee-expelliarmus/evt2_sample.raw 40"; do
    read -r path copies <<<"$rec"
    name=$(basename "${path%.*}") clean=../shared/data/$path
    if [ "${RELABEL_OWN_DEFECTS:-1}" = 1 ]; then
      clean="$out/scenes/$name-own-defects.h5"
      [ -f "$clean" ] || EVDENOISE="$cli" datasets/own-defects.sh "../shared/data/$path" "$clean" >/dev/null
      name+=-own-defects
    fi
    looped="$out/scenes/$name-x$copies.h5"
    [ -f "$looped" ] || EVDENOISE="$cli" bench/looped-recording.sh "$clean" "$copies" "$looped" >/dev/null
    geometry=$("$cli" info "$looped" | awk '$1 == "geometry" { print $2 }')
    add_mixes "$looped" "$out/streams/$name-x$copies" "${geometry%x*}" "${geometry#*x}" "$clean.defects.csv"
  done
else
  seed=7000
  for scene in "128x128 400 3 fast" "240x180 120 1 medium" "320x240 120 1 medium" "640x480 30 0.3 slow" "640x480 120 1 medium"; do
    read -r geometry speed clutter how <<<"$scene"
    seed=$((seed + 1))
    clean="$out/scenes/sim-$geometry-$how.h5"
    [ -f "$clean" ] || "$cli" simulate "$clean" --geometry "$geometry" --light 750 --duration 4 --speed "$speed" --clutter "$clutter" \
      --frame-rate 0 --seed "$seed" | head -n 1
    add_mixes "$clean" "$out/streams/sim-$geometry-$how" "${geometry%x*}" "${geometry#*x}"
  done
fi

printf '%-28s' "stream"
for model in "$@"; do printf ' | %-30s' "$(basename "$model" .safetensors): bal. acc. / AUC / hot"; done
echo
declare -A sum low
for f in "${streams[@]}"; do
  name=$(basename "$f" .h5)
  printf '%-28s' "$name"
  for model in "$@"; do
    tag=$(basename "$model" .safetensors)
    d="$out/scored/$tag/$name"
    if [ ! -f "$d/eval.json" ]; then
      mkdir -p "$d"
      "$cli" eval "$f" --protocol stream --warmup-ms 0 --filters stcf --model "$model" --hot-pixels "$f.hot.csv" --out "$d" >"$d.log" 2>&1 ||
        { cat "$d.log"; exit 1; }
    fi
    read -r ba auc hot < <(jq -r '.groups[0].methods[] | select(.method != "stcf") |
      "\(.measures.balanced_accuracy * 100) \(.roc.auc) \(if .hot.events > 0 then (1 - .hot.kept / .hot.events) * 100 else 100 end)"' "$d/eval.json")
    printf ' | %6.2f / %.4f / %6.2f %%        ' "$ba" "$auc" "$hot"
    sum[$tag]=$(awk -v a="${sum[$tag]:-0 0 0}" -v b="$ba" -v c="$auc" -v h="$hot" 'BEGIN { split(a, s, " "); print s[1] + b, s[2] + c, s[3] + h }')
    low[$tag]=$(awk -v a="${low[$tag]:-1000 1000 1000}" -v b="$ba" -v c="$auc" -v h="$hot" 'BEGIN { split(a, s, " ");
      print (b < s[1] ? b : s[1]), (c < s[2] ? c : s[2]), (h < s[3] ? h : s[3]) }')
  done
  echo
done
n=${#streams[@]}
for model in "$@"; do
  tag=$(basename "$model" .safetensors)
  awk -v tag="$tag" -v s="${sum[$tag]}" -v l="${low[$tag]}" -v n="$n" 'BEGIN { split(s, a, " "); split(l, b, " ");
    printf "%s: mean %.2f %% / %.4f / %.2f %% hot removed; lowest %.2f %% / %.4f / %.2f %%\n", tag, a[1] / n, a[2] / n, a[3] / n, b[1], b[2], b[3] }'
done
