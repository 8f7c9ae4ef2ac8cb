#!/usr/bin/env bash
# Packs what the GPU machine needs to run binaries built here (it has no OpenCV or Debian
# libraries): the CLI, the CUDA tests and the benchmark, the shared libraries they link (libc and
# the toolchain's own excepted), a 500-px and a 2048-px photo as PPM for the tests and the
# benchmark, and photos for the pipeline. Then carry DEST.tar.xz and, there:
#   tar xJf bundle.tar.xz -C /tmp && export LD_LIBRARY_PATH=/tmp/bundle/lib
#   RETARGET_CUDA_TEST_PPM=/tmp/bundle/data/photo500.ppm /tmp/bundle/bin/retarget_cuda_tests
#   /tmp/bundle/bin/bench_cuda_synthesis --photo500 /tmp/bundle/data/photo500.ppm --photo2048 …
#   BACKENDS=cuda cuda/bench/pipeline_on_gpu.sh /tmp/bundle/bin/retarget OUT /tmp/bundle/photos/*
#
#   [NEW_BUILD=DIR] cuda/bench/bundle_for_gpu.sh [BUILD_DIR] [DEST]    (default build, .device/bundle)
# NEW_BUILD adds a second build's three binaries as DEST/new/ (a branch to compare with BUILD_DIR's
# in the same run: cuda/bench/compare_on_gpu.sh).
# Photos: ../shared/data/photos/small and the originals of ../shared/data/get-originals.sh
# (~/.cache/retarget-photos), resized to 2048 px with ImageMagick.
set -euo pipefail
build=${1:-build} dest=${2:-.device/bundle}
small=../shared/data/photos/small originals=${RETARGET_PHOTOS:-$HOME/.cache/retarget-photos}
binaries() { echo "$1/core/cli/retarget" "$1/tests/retarget_cuda_tests" "$1/cuda/bench_cuda_synthesis"; }
read -ra linked <<<"$(binaries "$build")"
rm -rf "$dest" && mkdir -p "$dest"/{bin,lib,data,photos}
cp "${linked[@]}" "$dest/bin/"
if [ -n "${NEW_BUILD:-}" ]; then
  read -ra new_bins <<<"$(binaries "$NEW_BUILD")"
  mkdir -p "$dest/new"
  cp "${new_bins[@]}" "$dest/new/"
  linked+=("${new_bins[@]}")
fi
ldd "${linked[@]}" | awk '/=>/ {print $3}' | sort -u |
  grep -vE '/(libc|libm|libstdc\+\+|libgcc_s|ld-linux[^/]*|libcuda)\.so' | xargs -I{} cp -L {} "$dest/lib/"
# Whatever photos are missing are left out (with a note), the rest is still packed.
for p in autumn_valley_lomiri grass_skimage meadow_mountains_lomiri stream_life_lomiri; do
  if [ -f "$small/$p.png" ]; then cp "$small/$p.png" "$dest/photos/"; else echo "bundle: no $small/$p.png" >&2; fi
done
for p in autumn_valley_lomiri meadow_mountains_lomiri stream_life_lomiri; do
  original=$(ls "$originals/$p".{jpg,png} 2>/dev/null | head -1 || true)
  if [ -n "$original" ]; then
    convert "$original" -resize 2048x2048 -quality 92 "$dest/photos/${p}_2048.jpg"
  else
    echo "bundle: no original of $p in $originals" >&2
  fi
done
for pair in "autumn_valley_lomiri.png photo500" "autumn_valley_lomiri_2048.jpg photo2048"; do
  set -- $pair
  if [ -f "$dest/photos/$1" ]; then convert "$dest/photos/$1" "$dest/data/$2.ppm"; fi
done
tar cJf "$dest.tar.xz" -C "$(dirname "$dest")" "$(basename "$dest")"
du -h "$dest.tar.xz"
