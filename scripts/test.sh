#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds, runs the unit tests, runs them again
# under AddressSanitizer + UndefinedBehaviorSanitizer, then fuzzes every reader briefly.
# Usage: scripts/test.sh [FUZZ_SECONDS_PER_READER (a cap, default 60; see scripts/fuzz.sh)]
set -euo pipefail
cd "$(dirname "$0")/.."
fuzz_seconds=${1:-60}
scripts/install-deps.sh
if [ ! -d ../shared/data ]; then
  echo "[test] ../shared/data is absent: the tests that read real recordings will SKIP (each says so)"
fi

echo "[test] 1/3 build and unit tests (build/)"
scripts/build.sh build
ctest --test-dir build --output-on-failure -j2

echo "[test] 2/3 the same tests under ASan + UBSan (build-asan/)"
scripts/build.sh build-asan -DEVD_SANITIZE=address,undefined -DEVD_BUILD_BENCHMARKS=OFF -DEVD_BUILD_EXAMPLES=OFF
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j2

echo "[test] 3/3 fuzzing every reader: a fixed seed, 150000 inputs each, at most ${fuzz_seconds}s (build-fuzz/)"
scripts/fuzz.sh "$fuzz_seconds"
echo "[test] all passed"
