#!/bin/bash
# Regenerates the README screenshots: the real editor, under Xvfb, saving its own framebuffer
# (--screenshot) once each view is ready, on the bundled sample with the demo session's strokes
# (a T-mask eraser and a protect stroke on the big dandelion, T-mask paint on the grass, a discard
# stroke on the right).
#
#   resources/screenshots/make_screenshots.sh [path/to/retarget-studio]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
studio=${1:-$here/../../build-gui/gui/retarget-studio}
session=$here/demo-session.json
export XDG_CONFIG_HOME=$(mktemp -d)  # leave the user's recent-files list alone
trap 'rm -rf "$XDG_CONFIG_HOME"' EXIT
for view in original tmask saliency initial live result split; do
  xvfb-run -a -s "-screen 0 1280x800x24" "$studio" --session "$session" --view "$view" \
    --window 1120x680 --screenshot "$here/$view.png"
  # Smaller files, same pixels: recompress with the strongest zlib setting.
  if command -v convert >/dev/null; then
    convert "$here/$view.png" -define png:compression-level=9 -define png:compression-filter=5 "$here/$view.png"
  fi
done
ls -l "$here"/*.png
