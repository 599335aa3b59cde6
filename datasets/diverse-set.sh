#!/usr/bin/env bash
# Rebuilds the diverse training set: graph samples from many sensors, scene densities and noise
# kinds, so that a model trained on it decides well on a camera it never saw
# (datasets/generalization.sh measures that on recordings it holds none of).
#
# Scenes:
#   - the simulator (office light, so that nearly every event is signal) at 128x128, 240x180,
#     320x240, 346x260, 640x480 and 1280x720, each in three ways: slow over a sparse scene
#     (30 px/s, clutter 0.3), medium (120 px/s, clutter 1) and fast over a cluttered one
#     (400 px/s, clutter 3);
#   - the recordings training may use: the DAVIS346 demo-01 and AEStream's davis, the Prophesee
#     EVT 2.0 (Gen3 640x480) and EVT 3.0 (Gen4 1280x720) samples, four noise mixes each; their own
#     defect pixels (isolated, one-sided, kHz: datasets/own-defects.sh) labelled noise.
# Every scene gets its own noise mix, drawn from its seed: shot noise log-uniform in 0.1-10
# Hz/pixel with a per-pixel spread of 0.3-0.7 decades, leak noise of 0-0.4 Hz/pixel with 10-30 %
# jitter, hot pixels (one per 1,000-10,000 pixels, at least 3, each at a rate log-uniform in
# 10-1000 Hz; in half of the scenes each with a polarity of its own), and in half of the
# scenes the sensor's own noise from the 640x480 libcaer recording of no scene (tiled or cropped,
# a seeded 30-100 % of it). The scenes of the standard benchmark set (datasets/benchmark-set.sh)
# come first, with the same seed, so that its samples and its train/test split are exactly those of
# benchmark.h5 and its test split can be scored by the same scene tags. 4000 real + 4000 noise
# events are sampled per scene, 40 % of the noise from hot pixels (they are a small share of
# the noise, and what gives them away must still be learned), split 80/20.
# Usage: datasets/diverse-set.sh [OUT_DIR (default out/datasets)] [NAME (default diverse)] [more `dataset build` options]
#   STRETCHES="S..." adds the training recordings once more per factor, their time stretched by S.
#   RELABEL_OWN_DEFECTS=0 leaves the training recordings' own defect pixels labelled real, as the
#   recordings come (the default, 1, labels them noise and lists them as hot pixels before the
#   noise goes in: datasets/own-defects.sh; docs/generalization.md, step 21).
#   SIM_SECONDS=S makes the simulated scenes S seconds long (default 1; HD half of it), in a
#   fresh OUT_DIR: a scene once made is kept whatever its length.
#   EXCLUDE="TAG..." in the environment leaves the scenes of those tags out (e.g. "real-gen4 sim-1280x720":
#   a model that never saw an HD sensor, to validate on one).
# Writes OUT_DIR/NAME.h5 (not in git); the scenes in OUT_DIR/diverse/ are made once (each is
# deterministic). About 15 minutes on this 2-core VM. Needs build/app/evdenoise and ../shared/data.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/datasets}
name=${2:-diverse}
shift $(( $# < 2 ? $# : 2 ))
cli=${EVDENOISE:-build/app/evdenoise}  # another binary, e.g. a copy that a rebuild leaves alone
data=../shared/data
noise_only=$data/ros-event-camera-codecs/libcaer_rollover.libcaer-payload.bin
dir=$out/diverse
mkdir -p "$dir"

# The noise mix of the scene with seed $1 on a sensor of $2 pixels, as `evdenoise inject` options.
mix_of() {
  awk -v seed="$1" -v pixels="$2" -v noise_only="$noise_only" 'BEGIN {
    srand(seed);
    shot = exp(log(0.1) + rand() * log(100));
    spread = 0.3 + 0.4 * rand();
    leak = 0.4 * rand(); jitter = 0.1 + 0.2 * rand();
    hot = int(pixels / exp(log(1000) + rand() * log(10))); if (hot < 3) hot = 3;
    fixed = rand() < 0.5 ? " --hot-fixed-polarity" : "";
    recorded = rand() < 0.5 ? sprintf(" --noise-from %s --noise-from-geometry 640x480 --noise-from-keep %.3f", noise_only, 0.3 + 0.7 * rand()) : "";
    printf "--shot-rate %.4f --rate-spread %.3f --leak-rate %.4f --leak-jitter %.3f --hot-pixels %d --hot-rate 10 --hot-rate-max 1000%s%s\n",
           shot, spread, leak, jitter, hot, fixed, recorded;
  }'
}

# Injects scene $1 (a clean stream) into $2 with the mix of seed $3 (and `inject` options $4).
noisy() {
  local clean=$1 f=$2 seed=$3 extra=${4:-} g
  [ -f "$f" ] && return 0
  g=$("$cli" info "$clean" | awk '$1 == "geometry" { print $2 }')
  local mix
  mix=$(mix_of "$seed" $(( ${g%x*} * ${g#*x} )))
  # shellcheck disable=SC2086
  "$cli" inject "$clean" "$f" $mix $extra --seed "$seed" | head -n 1
}

mapfile -t scenes < <(datasets/benchmark-set.sh "$out" 2 benchmark --list)
seed=1000
for geometry in 128x128 240x180 320x240 346x260 640x480 1280x720; do
  duration=${SIM_SECONDS:-1}
  [ "$geometry" = 1280x720 ] && duration=$(awk -v d="$duration" 'BEGIN { print d / 2 }')
  for way in "30 0.3 slow" "120 1 medium" "400 3 fast"; do
    read -r speed clutter how <<<"$way"
    seed=$((seed + 1))
    clean="$dir/sim-$geometry-$how.h5"
    [ -f "$clean" ] || "$cli" simulate "$clean" --geometry "$geometry" --light 750 --duration "$duration" --speed "$speed" --clutter "$clutter" \
      --frame-rate 0 --seed "$seed" | head -n 1
    f="$dir/sim-$geometry-$how-noisy.h5"
    noisy "$clean" "$f" "$seed"
    scenes+=("$f@sim-$geometry")
  done
done
for rec in emlb-demo-davis346/demo-01.aedat4:davis346 aestream-davis346/davis.aedat4:davis346 prophesee-expelliarmus/evt2_sample.raw:gen3 \
           prophesee-expelliarmus/evt3_sample.raw:gen4; do
  path=${rec%%:*} tag=${rec##*:}
  recording=$(basename "${path%.*}") clean=$data/$path suffix=
  if [ "${RELABEL_OWN_DEFECTS:-1}" = 1 ]; then
    clean="$dir/$recording-own-defects.h5" suffix=-own-defects
    [ -f "$clean" ] || EVDENOISE="$cli" datasets/own-defects.sh "$data/$path" "$clean"
  fi
  for k in 1 2 3 4; do
    seed=$((seed + 1))
    f="$dir/$recording-mix$k$suffix.h5"
    if [ ! -f "$f" ]; then
      noisy "$clean" "$f" "$seed"
      # The recording's own defect pixels are hot pixels too, for the samples' hot share.
      [ -z "$suffix" ] || tail -n +2 "$clean.defects.csv" >>"$f.hot.csv"
    fi
    scenes+=("$f@real-$tag")
  done
done
# STRETCHES="S..." in the environment: each training recording once more per factor, its time
# stretched by S (> 1 a slower, sparser scene) before a noise mix of its own goes in.
for stretch in ${STRETCHES:-}; do
  for rec in emlb-demo-davis346/demo-01.aedat4:davis346 aestream-davis346/davis.aedat4:davis346 prophesee-expelliarmus/evt2_sample.raw:gen3 \
             prophesee-expelliarmus/evt3_sample.raw:gen4; do
    path=${rec%%:*} tag=${rec##*:}
    seed=$((seed + 1))
    f="$dir/$(basename "${path%.*}")-stretch$stretch.h5"
    noisy "$data/$path" "$f" "$seed" "--time-stretch $stretch"
    scenes+=("$f@real-$tag")
  done
done
kept=()
for scene in "${scenes[@]}"; do
  case " ${EXCLUDE:-} " in *" ${scene##*@} "*) ;; *) kept+=("$scene") ;; esac
done
"$cli" dataset build "$out/$name.h5" "${kept[@]}" --per-class 4000 --train 0.8 --seed 1 --hot-share 0.4 "$@"
