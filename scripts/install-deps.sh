#!/usr/bin/env bash
# Installs the Debian 12 packages evdenoise builds with, only those not yet installed.
# Everything comes from Debian's archive through apt-get; nothing else is downloaded.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config ccache
  clang libclang-rt-14-dev          # libFuzzer targets
  libtbb-dev libeigen3-dev libconcurrentqueue-dev
  libspdlog-dev libfmt-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  liblz4-dev libzstd-dev zlib1g-dev
  libflatbuffers-dev flatbuffers-compiler flatbuffers-compiler-dev
  libpugixml-dev libhdf5-dev libmatio-dev libpng-dev nlohmann-json3-dev
  hdf5-filter-plugin-blosc-serial  # DSEC files compress their HDF5 columns with Blosc
  libopencv-imgproc-dev libnanoflann-dev  # KoGTL: Canny edges, k-d tree for ICP
  libcairo2-dev fonts-dejavu-core  # charts (ROC, SR/NR over time) drawn as PNG
  libtorch-dev                     # the trainer and its parity test (optional for everything else)
  pybind11-dev python3-dev python3-numpy python3-pytest  # the Python module and its tests
  python3-dask python3-distributed  # examples/dask_denoise.py and its test
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "[install-deps] all ${#packages[@]} Debian packages already installed"
  exit 0
fi

echo "[install-deps] installing: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
