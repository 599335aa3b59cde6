#!/usr/bin/env bash
# The cross-sensor evaluation: a model on cameras and scenes it never saw, against every classical
# filter with its setting picked the way a user without labels for their camera would have to,
# on labelled recordings of other cameras.
#
# Every recording gets the same three noise mixes, injected (`evdenoise inject`): shot noise with
# a per-pixel rate spread of half a decade, leak noise with jitter and hot pixels (one per 5,000
# pixels, at least 3, each of a polarity of its own, rates log-uniform in 50-1000 Hz):
#   low   shot 0.5 Hz/pixel, leak 0.1 Hz/pixel (jitter 0.1)
#   mid   shot 2 Hz/pixel,   leak 0.2 Hz/pixel (jitter 0.15)
#   high  shot 6 Hz/pixel,   leak 0.3 Hz/pixel (jitter 0.2)
# The recorded events are labelled real (their own sensor noise included), the injected ones noise.
# Every event is scored (the stream protocol, no warm-up) by balanced accuracy, (TPR + TNR) / 2.
#
# The filters (the documented ones, STCF over squares of 3x3 to 11x11 with k from 1 to 32, Yang's
# density filter with radii 1-3 and densities 1-6, hot-pixel chains; each with its dt swept 1/16 to
# 16 times) are decided on the tuning recordings with the same mix; a filter's setting is the one
# with the best mean balanced accuracy over them, and the best filter is the one best there. The
# oracle is the filter and setting best on the scored events themselves, an upper bound no user
# could reach. The model is decided through the pipeline with no setting changed.
#
# Usage: datasets/generalization.sh [OUT_DIR (default out/generalization)] [MODEL (default the shipped one)]
#          [--tune "REC..."] [--test "REC..."] [--tag NAME]
#   REC: a path under ../shared/data, optionally :WxH for a file without geometry.
#   Defaults: tune on the recordings training may use (DAVIS346 demo-01 and AEStream's davis, the
#   Prophesee EVT 2.0 and EVT 3.0 samples), test on the test-only
#   ones (DOMEL Seq01/02/04 from a DAVIS346C, Tonic's DVXplorer 320x240, the eDVS128, Prophesee's
#   sparklers). `--test` with training recordings gives a validation run for choosing settings
#   (a recording scored is then left out of its own tuning). `--tag NAME` writes the scored
#   streams' results to OUT_DIR/NAME/ and the table to OUT_DIR/NAME.md (default test,
#   generalization), so that several models share the streams and the tuning.
# Writes OUT_DIR/streams/ (the labelled streams), OUT_DIR/tune/*.eval, OUT_DIR/test/*.eval (each
# with transfer.json and transfer-roc.png) and OUT_DIR/generalization.md, the table docs/results.md
# quotes. About 25 minutes on this 2-core VM. Needs build/app/evdenoise, jq and ../shared/data.
set -euo pipefail
cd "$(dirname "$0")/.."
out=out/generalization
model=data/models/default.safetensors
# Not the ROS bag's EVT 3.0 payload: it is the sensor's background activity almost alone (every
# method scores it near chance, AUC 0.53-0.60), so its "real" events would tune filters to noise.
tune="emlb-demo-davis346/demo-01.aedat4 aestream-davis346/davis.aedat4 prophesee-expelliarmus/evt2_sample.raw prophesee-expelliarmus/evt3_sample.raw"
test="domel-ems-gtnn/DOMEL_Seq01.mat:346x260 domel-ems-gtnn/DOMEL_Seq02.mat:346x260 domel-ems-gtnn/DOMEL_Seq04.mat:346x260 tonic-dvxplorer/sample.aedat4 edvs128-aedat2/DVS128-2017-03-21-short.aedat prophesee-expelliarmus/sparklers.raw"
positional=()
tag=""
while [ $# -gt 0 ]; do
  case $1 in
    --tune) tune=$2; shift 2 ;;
    --test) test=$2; shift 2 ;;
    --tag) tag=$2; shift 2 ;;
    *) positional+=("$1"); shift ;;
  esac
done
[ ${#positional[@]} -ge 1 ] && out=${positional[0]}
[ ${#positional[@]} -ge 2 ] && model=${positional[1]}
cli=${EVDENOISE:-build/app/evdenoise}  # another binary, e.g. a copy that a rebuild leaves alone
data=../shared/data
scored=$out/${tag:-test}
mkdir -p "$out/streams" "$out/tune" "$scored"

declare -A mixes=(
  [low]="--shot-rate 0.5 --leak-rate 0.1 --leak-jitter 0.1"
  [mid]="--shot-rate 2 --leak-rate 0.2 --leak-jitter 0.15"
  [high]="--shot-rate 6 --leak-rate 0.3 --leak-jitter 0.2"
)
mix_names="low mid high"

filters="yang,khodamoradi,liu:s=1,liu:s=2,nnb,baf,stcf,refractory,hotpixel,hotpixel+stcf,hotpixel+stcf:k=4,radius=2,hotpixel+stcf:k=8,radius=3"
for k in 1 2 3 4 5 6 8; do filters+=",stcf:k=$k,radius=1"; done
for k in 2 3 4 5 6 8 10 12 16; do filters+=",stcf:k=$k,radius=2"; done
for k in 4 6 8 10 12 16 20 24; do filters+=",stcf:k=$k,radius=3"; done
for k in 6 8 12 16 20 24 32; do filters+=",stcf:k=$k,radius=4"; done
for k in 8 12 16 20 24 32; do filters+=",stcf:k=$k,radius=5"; done
for r in 1 2 3; do for d in 1 2 4 6; do filters+=",yang:radius=$r,density=$d"; done; done

name_of() { local path=${1%%:*}; basename "${path%.*}"; }
geometry_of() { case $1 in *:*) echo "--geometry ${1##*:}" ;; esac; }

# A labelled stream per recording and mix, seeded by both (made once; each is deterministic).
stream_of() {
  local rec=$1 mix=$2 seed=$3
  local f="$out/streams/$(name_of "$rec")-$mix.h5"
  if [ ! -f "$f" ]; then
    local path=${rec%%:*} g
    g=$("$cli" info "$data/$path" $(geometry_of "$rec") | awk '$1 == "geometry" { print $2 }')
    local w=${g%x*} h=${g#*x}
    local hot=$(( w * h / 5000 > 3 ? w * h / 5000 : 3 ))
    # shellcheck disable=SC2086
    "$cli" inject "$data/$path" "$f" $(geometry_of "$rec") --ignore-input-labels ${mixes[$mix]} --rate-spread 0.5 \
      --hot-pixels "$hot" --hot-rate 50 --hot-rate-max 1000 --hot-fixed-polarity --seed "$seed" >/dev/null
  fi
  echo "$f"
}

eval_common=(--protocol stream --warmup-ms 0 --filters "$filters")
seed=100
for mix in $mix_names; do
  for rec in $tune; do
    seed=$((seed + 1))
    f=$(stream_of "$rec" "$mix" "$seed")
    d="$out/tune/$(name_of "$rec")-$mix.eval"
    if [ ! -f "$d/eval.json" ]; then
      echo "[generalization] tuning stream $(name_of "$rec") + $mix noise"
      "$cli" eval "$f" "${eval_common[@]}" --out "$d" >"$d.log" 2>&1 || { cat "$d.log"; exit 1; }
    fi
  done
  for rec in $test; do
    seed=$((seed + 1))
    # A recording is never tuned on when it is scored (leave one out, for validation runs).
    tune_dirs=()
    for t in $tune; do [ "$(name_of "$t")" != "$(name_of "$rec")" ] && tune_dirs+=("$out/tune/$(name_of "$t")-$mix.eval"); done
    [ -f "$out/streams/$(name_of "$rec")-$mix.h5" ] && f="$out/streams/$(name_of "$rec")-$mix.h5" || f=$(stream_of "$rec" "$mix" "$seed")
    d="$scored/$(name_of "$rec")-$mix.eval"
    echo "[generalization] scored stream $(name_of "$rec") + $mix noise"
    "$cli" eval "$f" "${eval_common[@]}" --model "$model" --hot-pixels "$f.hot.csv" --tune-from "${tune_dirs[@]}" --out "$d" >"$d.log" 2>&1 ||
      { cat "$d.log"; exit 1; }
    sed -n '/^the model against the filters tuned/,/^  model.s margin/p' "$d.log"
  done
done

# The table: one row per scored recording and mix.
table="$out/${tag:-generalization}.md"
{
  echo "| recording | noise | model: bal. acc. (TPR / TNR), AUC | hot-pixel events removed | best filter tuned on the training recordings: which, bal. acc. | oracle: best filter and setting on these events | highest filter AUC | model - tuned | model - oracle |"
  echo "|---|---|---|---|---|---|---|---|---|"
  for rec in $test; do
    for mix in $mix_names; do
      jq -r --arg rec "$(name_of "$rec")" --arg mix "$mix" '
        def pct: if . == null then "-" else (. * 1000 | round) as $v | "\($v / 10 | floor).\($v % 10)" end;
        def f3: if . == null then "-" else (. * 1000 | round / 1000 | tostring) end;
        # + 0: a margin that rounds to -0 prints as +0.
        def pts: if . == null then "-" else (. * 1000 | round / 10 + 0) as $v | (if $v >= 0 then "+" else "" end) + ($v | tostring) end;
        "| \($rec) | \($mix) | \(.model.score | pct) % (\(.model.TPR | f3) / \(.model.TNR | f3)), \(.model.AUC | f3) | \(.model.hot_removed_share | pct) % of \(.model.hot_events) | \(.train_tuned.filter) \(.train_tuned.swept) \(.train_tuned.value): \(.train_tuned.score | pct) % | \(.oracle.filter) \(.oracle.swept) \(.oracle.value): \(.oracle.score | pct) % | \(.highest_filter_auc.AUC | f3) (\(.highest_filter_auc.filter)) | \(.margin_over_train_tuned | pts) | \(.margin_over_oracle | pts) |"
      ' "$scored/$(name_of "$rec")-$mix.eval/transfer.json"
    done
  done
} >"$table"
echo
cat "$table"
echo
echo "[generalization] wrote $table (model: $model)"
