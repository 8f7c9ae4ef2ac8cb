#!/usr/bin/env bash
# The README's "run" command: sets up if needed, then runs the main job on a bundled sample photo.
# Until the editor lands this retargets resources/samples/dandelions.jpg to 50% width.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/core/cli/retarget ] || packaging/setup.sh
cmake --build build --parallel "$(nproc)" >/dev/null
mkdir -p out
build/core/cli/retarget resources/samples/dandelions.jpg -o out/dandelions_50pct.jpg --width 50% \
  --overwrite --dump-dir out/dandelions_dump --report out/dandelions_report.json
echo "result: $(pwd)/out/dandelions_50pct.jpg (intermediate images in out/dandelions_dump/)"
