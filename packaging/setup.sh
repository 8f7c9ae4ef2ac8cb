#!/usr/bin/env bash
# Installs every Debian 12 package the project needs (the one place they are listed), then
# configures and builds Release into build/. Idempotent and non-interactive; run as root on a
# fresh machine. Extra CMake arguments may be passed in RETARGET_CMAKE_ARGS.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  # build
  cmake ninja-build pkg-config g++ clang-format
  # engine
  libopencv-core-dev libopencv-imgproc-dev libjpeg62-turbo-dev libpng-dev libtiff-dev libwebp-dev
  libexif-dev libeigen3-dev libboost-graph-dev libcli11-dev nlohmann-json3-dev libfmt-dev
  # editor
  libglfw3-dev libimgui-dev libepoxy-dev
  # tests and benchmarks
  libgtest-dev libbenchmark-dev xvfb xauth xdotool imagemagick libimage-exiftool-perl
  # OpenBLAS starts threads before main(): the signal tests must pass beside them
  libopenblas0-pthread
  # quality benchmarks (tests/bench/*.py)
  python3-opencv
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# shellcheck disable=SC2086
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release ${RETARGET_CMAKE_ARGS:-} >/dev/null
cmake --build build --parallel "$(nproc)"
