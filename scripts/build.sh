#!/usr/bin/env bash
# Configures and builds one build tree. Usage: scripts/build.sh DIR [extra cmake arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
dir=$1
shift
cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DEVD_BUILD_TESTS=ON -DEVD_BUILD_BENCHMARKS=ON -DEVD_BUILD_EXAMPLES=ON "$@" >/dev/null
cmake --build "$dir" -j"$(nproc)"
