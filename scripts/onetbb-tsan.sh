#!/usr/bin/env bash
# Builds Debian's own oneTBB source package with -fsanitize=thread, once, into DIR/install.
# ThreadSanitizer only sees the synchronisation of instrumented code: against Debian's binary
# libtbb it cannot see the hand-off inside TBB's task queues and reports races that are not
# there. The source comes from Debian's archive (apt-get source), the same version as libtbb-dev.
# Usage: scripts/onetbb-tsan.sh DIR    (prints the TBB_DIR to pass to CMake)
set -euo pipefail
dest=$(realpath -m "$1")
config="$dest/install/lib/cmake/TBB/TBBConfig.cmake"
if [ -f "$config" ]; then
  dirname "$config"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
if ! grep -rqs "deb-src" /etc/apt/sources.list /etc/apt/sources.list.d/; then
  echo "[onetbb-tsan] enabling Debian source packages (deb-src) for apt-get source" >&2
  $SUDO tee /etc/apt/sources.list.d/evdenoise-deb-src.sources >/dev/null <<'EOF'
Types: deb-src
URIs: http://deb.debian.org/debian
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb-src
URIs: http://deb.debian.org/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  $SUDO apt-get update -qq
fi

version=$(dpkg-query -W -f='${Version}' libtbb-dev)
mkdir -p "$dest/src"
cd "$dest/src"
echo "[onetbb-tsan] fetching and unpacking Debian source onetbb=$version" >&2
apt-get source -qq "onetbb=$version" >/dev/null 2>&1 || apt-get source "onetbb=$version" >&2
src=$(find . -maxdepth 1 -type d -name 'onetbb-*' | head -n1)
echo "[onetbb-tsan] building libtbb with ThreadSanitizer (${src#./})" >&2
cmake -S "$src" -B "$dest/build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DTBB_SANITIZE=thread -DTBB_TEST=OFF -DTBB_STRICT=OFF -DTBBMALLOC_BUILD=OFF \
  -DCMAKE_INSTALL_PREFIX="$dest/install" >/dev/null
cmake --build "$dest/build" -j"$(nproc)" >/dev/null
cmake --install "$dest/build" >/dev/null
dirname "$config"
