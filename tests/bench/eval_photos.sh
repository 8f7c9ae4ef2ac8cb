#!/usr/bin/env bash
# Quality evaluation: `retarget eval` over the shared photos (../shared/data/photos/small, 500 px on
# the long side) at 50% width with all five methods. Writes OUT_DIR/results.md (table and
# per-category means), results.csv, every result and one contact sheet per photo.
# Usage: eval_photos.sh [BUILD_DIR] [OUT_DIR]   (about 15-30 minutes on 2 cores)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build}
out=${2:-$root/out/eval}
cli=$build/core/cli/retarget
[ -x "$cli" ] || { echo "build $cli first" >&2; exit 2; }
photos=$root/../shared/data/photos/small
if [ ! -d "$photos" ]; then
  echo "skipped: $photos is missing (the shared photo set is not part of the project)"
  exit 0
fi
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')," \
  "load average $(cut -d' ' -f1-3 /proc/loadavg)"
start=$(date +%s)
"$cli" eval "$photos" --width 50% --methods scale,crop,seam,multiop,synthesis --out-dir "$out" --overwrite
echo "done in $(( $(date +%s) - start )) s, load average $(cut -d' ' -f1-3 /proc/loadavg); table: $out/results.md"
