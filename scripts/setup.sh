#!/usr/bin/env bash
# Installs every Debian package Canopy needs (idempotent), then configures and builds.
#   scripts/setup.sh            install missing packages, configure, build (Release)
#   CANOPY_BUILD_DIR=...        build directory (default: build/release)
#   CANOPY_SKIP_BUILD=1         only install packages
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libbullet-dev libnlopt-cxx-dev libboost-dev
  libopencv-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libfmt-dev
  libegl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri libgbm1
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-matplotlib python3-yaml python3-dev python3-numpy python3-pytest pybind11-dev
  parallel slurm-wlm munge ffmpeg
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  sudo_cmd=()
  if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi

if [[ "${CANOPY_SKIP_BUILD:-0}" == 1 ]]; then exit 0; fi

build_dir="${CANOPY_BUILD_DIR:-$here/build/release}"
jobs="${CANOPY_JOBS:-$(nproc)}"
if [[ ! -f "$build_dir/CMakeCache.txt" ]]; then
  cmake -S "$here" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release ${CANOPY_CMAKE_ARGS:-} >&2
fi
cmake --build "$build_dir" -j "$jobs" >&2
