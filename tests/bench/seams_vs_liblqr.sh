#!/usr/bin/env bash
# Seam carving to 50% width: `retarget --method seam` against ImageMagick's -liquid-rescale
# (liblqr, GIMP's Liquid Rescale), the same images, one run, the same machine. Whole commands are
# timed (decode + carve + encode for both), best of N runs. Usage: seams_vs_liblqr.sh [BUILD_DIR] [N]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build}
runs=${2:-3}
cli=$build/core/cli/retarget
[ -x "$cli" ] || { echo "build $cli first" >&2; exit 2; }
command -v convert >/dev/null || { echo "ImageMagick's convert is needed (apt-get install imagemagick)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

images=("$root/resources/samples/chelsea_cat.png")
shared=$root/../shared/data/photos/small
if [ -d "$shared" ]; then
  images+=("$shared/meadow_mountains_lomiri.png")
  # A 2048-px version (upscaled from the 500-px copy unless the originals were extracted).
  orig=${RETARGET_PHOTOS:-$HOME/.cache/retarget-photos}/meadow_mountains_lomiri.png
  src=$shared/meadow_mountains_lomiri.png
  [ -f "$orig" ] && src=$orig
  convert "$src" -resize 2048x2048 "$work/meadow_2048.png"
  images+=("$work/meadow_2048.png")
else
  convert "$root/resources/samples/chelsea_cat.png" -resize 2048x2048 "$work/chelsea_2048.png"
  images+=("$work/chelsea_2048.png")
fi

best() {  # best wall time in seconds of "$@" over $runs runs
  local b=""
  for _ in $(seq "$runs"); do
    local s e
    s=$(date +%s.%N)
    "$@" >/dev/null 2>&1
    e=$(date +%s.%N)
    b=$(echo "$s $e ${b:-1e9}" | awk '{t=$2-$1; print (t<$3)?t:$3}')
  done
  echo "$b"
}

echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
printf "%-28s %11s %10s %10s %7s\n" image size retarget_s liblqr_s ratio
for img in "${images[@]}"; do
  size=$(identify -format "%wx%h" "$img")
  ours=$(best "$cli" "$img" -o "$work/ours.png" --width 50% --method seam --overwrite -q)
  lqr=$(best convert "$img" -liquid-rescale 50%x100% "$work/lqr.png")
  printf "%-28s %11s %10.3f %10.3f %7.2f\n" "$(basename "$img")" "$size" "$ours" "$lqr" \
    "$(echo "$ours $lqr" | awk '{print $1/$2}')"
done
