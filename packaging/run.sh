#!/usr/bin/env bash
# The README's "run" command: sets up if needed, then opens the editor on the bundled sample photo.
# Without a display (or in a build without the editor) it runs the same job headless instead:
# resources/samples/dandelions.jpg to 50% width with the command-line tool.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/core/cli/retarget ] || packaging/setup.sh
cmake --build build --parallel "$(nproc)" >/dev/null
sample=resources/samples/dandelions.jpg
if [ -x build/gui/retarget-studio ] && { [ -n "${DISPLAY:-}" ] || [ -n "${WAYLAND_DISPLAY:-}" ]; }; then
  exec build/gui/retarget-studio "$sample" --width 50%
fi
[ -x build/gui/retarget-studio ] && echo "no display: running the job headless (retarget-studio needs a display)"
mkdir -p out
build/core/cli/retarget "$sample" -o out/dandelions_50pct.jpg --width 50% \
  --overwrite --dump-dir out/dandelions_dump --report out/dandelions_report.json
echo "result: $(pwd)/out/dandelions_50pct.jpg (intermediate images in out/dandelions_dump/)"
