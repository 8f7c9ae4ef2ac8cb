#!/usr/bin/env bash
# The whole pipeline (`retarget IN -o OUT --width 50%`, method synthesis, the CPU backend) on a
# ~500 px, a ~2048 px and a 24 MP (6000x4000) photo: per-stage seconds from --report, wall time and
# peak resident memory (the report's peak_rss_mib), and the machine it ran on. Targets on a 2-core
# CPU machine: under 20 s at 500 px -> 250 px, under 3 minutes at 2048 px, under 30 s and 2 GB at
# 24 MP.
# Usage: pipeline_benchmark.sh [BUILD_DIR]
# The 2048-px photo is made from the full-resolution original when it has been extracted
# (../shared/data/get-originals.sh; RETARGET_PHOTOS names its folder), else upscaled from 500 px.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build}
cli=$build/core/cli/retarget
[ -x "$cli" ] || { echo "build $cli first" >&2; exit 2; }
command -v jq >/dev/null || { echo "jq is needed to read the reports (apt-get install jq)" >&2; exit 2; }
command -v convert >/dev/null || { echo "ImageMagick's convert is needed (apt-get install imagemagick)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

images=("$root/resources/samples/dandelions.jpg")
shared=$root/../shared/data/photos/small
name=meadow_mountains_lomiri
originals=${RETARGET_PHOTOS:-$HOME/.cache/retarget-photos}
if [ -d "$shared" ]; then
  images+=("$shared/$name.png")
  src=$shared/$name.png
  [ -f "$originals/$name.jpg" ] && src=$originals/$name.jpg
else
  src=$root/resources/samples/dandelions.jpg
fi
[ "$src" = "$originals/$name.jpg" ] || echo "note: no full-resolution original found: the 2048-px photo is upscaled from $src"
convert "$src" -filter Lanczos -resize 2048x2048 "$work/$(basename "${src%.*}")_2048.png"
images+=("$work/$(basename "${src%.*}")_2048.png")
# 24 MP: a 3:2 original (sunset_hill, 4272x2848) brought to 6000x4000, as a camera of that size
# would give it. Skipped without the originals.
big=$originals/sunset_hill_lomiri.jpg
if [ -f "$big" ]; then
  convert "$big" -filter Lanczos -resize 6000x4000! -quality 92 "$work/sunset_hill_24mp.jpg"
  images+=("$work/sunset_hill_24mp.jpg")
else
  echo "note: no $big (../shared/data/get-originals.sh): the 24 MP case is skipped"
fi

echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')," \
  "$(awk '/MemTotal/ {printf "%.0f GiB", $2 / 1048576}' /proc/meminfo); $("$cli" --version | head -1)"
stages=(load texture tmask significance smoothing plan replay synthesis merge save)
heads=(load texture tmask signif smooth plan replay synth merge save)
printf "%-32s %9s" image size
for s in "${heads[@]}"; do printf " %7s" "$s"; done
printf " %8s %9s %s\n" wall_s peak_MiB "load average (before)"
for img in "${images[@]}"; do
  load=$(cut -d' ' -f1-3 /proc/loadavg)
  size=$(identify -format "%wx%h" "$img")
  rm -f "$work/out.png" "$work/report.json"
  s=$(date +%s.%N)
  "$cli" "$img" -o "$work/out.png" --width 50% --report "$work/report.json" -q
  e=$(date +%s.%N)
  printf "%-32s %9s" "$(basename "$img")" "$size"
  for st in "${stages[@]}"; do
    printf " %7.2f" "$(jq --arg s "$st" '[.stages[] | select(.stage == $s) | .ms] | add // 0 | . / 1000' \
      "$work/report.json")"
  done
  printf " %8.2f %9.0f %s\n" "$(echo "$s $e" | awk '{print $2 - $1}')" \
    "$(jq '.peak_rss_mib' "$work/report.json")" "$load"
  # Per level: output size, EM iterations, seconds, and the seconds of each iteration (the first
  # M-step of a level searches the whole exemplar, the later ones a window).
  jq -r '"  synthesis levels: " + ([.synthesis_levels[] | "\(.width)x\(.height) \(.iterations) it \(.ms / 1000 * 100 | round / 100) s" + (if .iteration_ms then " [" + ([.iteration_ms[] | . / 1000 * 100 | round / 100 | tostring] | join(" ")) + "]" else "" end)] | join(", "))' \
    "$work/report.json"
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
