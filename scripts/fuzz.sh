#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each reader's fuzzer, and the
# network stream's, from a seed corpus of small valid files: a fixed random seed and a fixed
# number of inputs, capped at SECONDS, so that a CI run is repeatable; FUZZ_SEED and FUZZ_RUNS
# change them for longer hunts by hand. Usage: scripts/fuzz.sh [SECONDS_PER_READER]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-20}
fuzz_seed=${FUZZ_SEED:-1}
fuzz_runs=${FUZZ_RUNS:-150000}
build=build-fuzz
CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DEVD_BUILD_FUZZERS=ON -DEVD_BUILD_TESTS=OFF -DEVD_BUILD_BENCHMARKS=OFF -DEVD_BUILD_EXAMPLES=OFF \
  -DEVD_SANITIZE=address,undefined >/dev/null
cmake --build "$build" -j2

# Seeds: each format written by the program itself from a short generated stream, plus the
# head of one real recording per format where ../shared/data has it.
seeds="$build/seeds"
rm -rf "$seeds"
mkdir -p "$seeds"
cli=build/app/evdenoise
if [ ! -x "$cli" ]; then
  cmake -S . -B build -G Ninja >/dev/null && cmake --build build --target evdenoise_cli -j2
fi
"$cli" generate "$seeds/gen.aedat4" --duration 0.01 --geometry 64x48 >/dev/null
for ext in txt csv aedat raw dat h5 mat; do
  "$cli" convert "$seeds/gen.aedat4" "$seeds/gen.$ext" >/dev/null
done
# What the network output sends: the AEDAT 4.0 stream without its magic line (and without a table).
"$cli" convert "$seeds/gen.aedat4" - --to aedat4 2>/dev/null | tail -c +15 > "$seeds/gen.network"
head_of() { [ -f "$1" ] && head -c "$2" "$1" > "$3" || true; }
data=../shared/data
head_of "$data/prophesee-expelliarmus/evt3_test_pedestrians.raw" 4000 "$seeds/ped.evt3"
head_of "$data/ros-event-camera-codecs/libcaer_rollover.libcaer-payload.bin" 4000 "$seeds/roll.libcaer"
head_of "$data/edvs128-aedat2/DVS128-2017-03-21-short.aedat" 5000 "$seeds/edvs.aedat"
head_of "$data/prophesee-expelliarmus/NCARS_obj_004397_td.dat" 2000 "$seeds/ncars.dat"

seed_for() {
  case "$1" in
    text) echo gen.txt ;; csv) echo gen.csv ;; aedat2) echo "gen.aedat edvs.aedat" ;; aedat3) echo "" ;;
    aedat4) echo gen.aedat4 ;; evt2) echo gen.raw ;; evt3) echo ped.evt3 ;; dat) echo "gen.dat ncars.dat" ;;
    hdf5) echo gen.h5 ;; mat) echo gen.mat ;; libcaer) echo roll.libcaer ;; network) echo gen.network ;;
  esac
}

failed=0
for format in text csv aedat2 aedat3 aedat4 evt2 evt3 dat hdf5 mat libcaer network; do
  corpus="$build/corpus/$format"
  rm -rf "$corpus"  # the fuzzer adds to its corpus: start each run from the seeds alone
  mkdir -p "$corpus"
  for s in $(seed_for "$format"); do [ -f "$seeds/$s" ] && cp "$seeds/$s" "$corpus/"; done
  for r in tests/fuzz/regressions/"$format"-* tests/fuzz/huge-allocations/"$format"-*; do
    [ -f "$r" ] && cp "$r" "$corpus/"
  done
  [ "$format" = aedat3 ] && printf '#!AER-DAT3.1\r\n#Source 1: DAVIS346\r\n#!END-HEADER\r\n' > "$corpus/header"
  # libhdf5 and libmatio leak small allocations on some corrupt files (inside the libraries,
  # not in our calls); leak checking stays on for every reader of our own.
  # They also ask malloc for whatever a corrupt size says; glibc returns NULL for an impossible
  # size and they report it, where ASan would abort unless told to behave the same way. A size
  # that is merely absurd (12 GB for a 15 KB file, huge-allocations/hdf5-object-header-size-12GB.h5)
  # succeeds lazily outside ASan and fails on the read that follows, in under a second; under
  # ASan, poisoning its shadow on free takes longer than the 10 s timeout, so allocations past
  # 1 GB fail here as an impossible one would.
  leaks=1
  asan="${ASAN_OPTIONS:-}"
  case "$format" in
    hdf5|mat) leaks=0; asan="detect_leaks=0:allocator_may_return_null=1:max_allocation_size_mb=1024:$asan" ;;
  esac
  echo "[fuzz] $format: ${seconds}s"
  if ! ASAN_OPTIONS="$asan" "$build/tests/fuzz/fuzz_$format" "$corpus" -seed="$fuzz_seed" -runs="$fuzz_runs" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
       -detect_leaks=$leaks \
       -print_final_stats=1 -artifact_prefix="$build/crash-$format-" > "$build/fuzz-$format.log" 2>&1; then
    echo "[fuzz] $format FAILED: see $build/fuzz-$format.log"; tail -40 "$build/fuzz-$format.log"; failed=1
  else
    grep -E "stat::number_of_executed_units" "$build/fuzz-$format.log" | sed "s/^/[fuzz] $format /"
  fi
done
exit $failed
