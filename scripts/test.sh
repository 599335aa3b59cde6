#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds, runs the unit tests, runs them again
# under AddressSanitizer + UndefinedBehaviorSanitizer, the multi-threaded pipeline tests under
# ThreadSanitizer (against a oneTBB built with it), then fuzzes every reader briefly. The libtorch
# trainer and its parity tests run in the first, normal build; the sanitizer builds leave them out,
# as libtorch itself is not instrumented.
# Usage: scripts/test.sh [FUZZ_SECONDS_PER_READER (a cap, default 60; see scripts/fuzz.sh)]
set -euo pipefail
cd "$(dirname "$0")/.."
fuzz_seconds=${1:-60}
scripts/install-deps.sh
if [ ! -d ../shared/data ]; then
  echo "[test] ../shared/data is absent: the tests that read real recordings will SKIP (each says so)"
fi

echo "[test] 1/4 build and unit tests (build/)"
scripts/build.sh build
ctest --test-dir build --output-on-failure -j2

echo "[test] 2/4 the same tests under ASan + UBSan (build-asan/)"
scripts/build.sh build-asan -DEVD_SANITIZE=address,undefined -DEVD_WITH_TORCH=OFF -DEVD_BUILD_BENCHMARKS=OFF -DEVD_BUILD_EXAMPLES=OFF
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  LSAN_OPTIONS=suppressions="$PWD/tests/lsan.supp" ctest --test-dir build-asan --output-on-failure -j2

echo "[test] 3/4 the multi-threaded pipeline tests under ThreadSanitizer (build-tsan/)"
tbb_tsan=$(scripts/onetbb-tsan.sh build-tsan-onetbb)
scripts/build.sh build-tsan -DEVD_SANITIZE=thread -DEVD_WITH_TORCH=OFF -DTBB_DIR="$tbb_tsan" \
  -DEVD_BUILD_BENCHMARKS=OFF -DEVD_BUILD_EXAMPLES=OFF
TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1 \
  ctest --test-dir build-tsan --output-on-failure -j2 -R '^(Denoiser|NetworkStream)[./]'

echo "[test] 4/4 fuzzing every reader: a fixed seed, 150000 inputs each, at most ${fuzz_seconds}s (build-fuzz/)"
scripts/fuzz.sh "$fuzz_seconds"
echo "[test] all passed"
