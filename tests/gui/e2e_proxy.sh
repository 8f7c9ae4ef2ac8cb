#!/usr/bin/env bash
# The preview pipe, end to end on a 24 MP photo (a bundled sample brought to 6000x4000): the
# editor analyses and synthesizes on its proxy, a stroke updates the preview, a drag of the width
# slider shows live sketches and then the synthesized preview of the new size, the export renders
# the full resolution in the background while another stroke's preview arrives, and the exported
# photo has the full target size (the width the drag left, the height 4000). Prints the seconds
# from a stroke to its preview, the sketches and the frame times; it asserts no timing. With
# E2E_SHOTS=DIR it leaves screenshots of the drag and the editor's log there.
#   e2e_proxy.sh STUDIO SAMPLE
set -euo pipefail
source "$(dirname "$0")/e2e_lib.sh"

if [[ "${1:-}" != "--inner" ]]; then
  e2e_under_xvfb "$0" "$1" "$2" convert identify
  echo "e2e: ${SECONDS} s in total, Xvfb start-up included"
  if [[ $status -ne 0 && -f "$work/studio.log" ]]; then echo "--- studio log"; cat "$work/studio.log"; fi
  exit $status
fi

# ---- inside Xvfb ------------------------------------------------------------------------------
studio=$2 work=$3
export XDG_CONFIG_HOME="$work/config" XDG_STATE_HOME="$work/config/state"
fail() { echo "FAIL: $*"; exit 1; }
convert "$work/photo.jpg" -resize 6000x4000! -quality 90 "$work/big.jpg"
t0=$(date +%s)
elapsed() { echo $(( $(date +%s) - t0 )); }

"$studio" "$work/big.jpg" --width 50% --window 1200x760 --stats >"$work/studio.log" 2>&1 &
pid=$!
trap 'kill $pid 2>/dev/null || true' EXIT
e2e_find_window $pid

# Paints a stroke across the canvas at height $1, runs (R) and waits for preview number $2.
stroke_and_preview() {
  local y=$1 n=$2 start
  e2e_paint "$wid" $((cx - 100)) $((cx + 100)) "$y"
  sleep 0.3
  start=$(date +%s.%N)
  xdotool key r
  e2e_wait_log_line "retarget-studio: preview [0-9]*x[0-9]* ready" "$n" 240
  echo "e2e: preview $n $(awk -v s="$start" -v e="$(date +%s.%N)" 'BEGIN {printf "%.1f", e - s}') s after its stroke"
}

e2e_wait_title "analysis ready" 240
echo "e2e: analysis of the proxy ready after $(elapsed) s"
grep -q "opened $work/big.jpg (6000x4000" "$work/studio.log" || fail "the photo did not open at 6000x4000"
eval "$(xdotool getwindowgeometry --shell "$wid")"
cx=$((300 + (WIDTH - 630) / 2)) cy=$((HEIGHT / 2))
stroke_and_preview "$cy" 1
grep -q "preview 640x853 ready" "$work/studio.log" || fail "the preview is not the proxy's 640x853"

# The width slider (its place from --stats' layout line), dragged as a person drags it: press at
# 50%, move right in steps, rest a moment still holding it (the synthesis follows), let go.
read -r sx sy sw sh < <(sed -n 's/^layout: width slider at \([0-9]*\) \([0-9]*\), \([0-9]*\) x \([0-9]*\)$/\1 \2 \3 \4/p' \
  "$work/studio.log" | head -1)
[[ -n "${sw:-}" ]] || fail "no layout line for the width slider"
at_percent() { echo $((sx + 6 + (sw - 12) * ($1 - 10) / 190)); }
slider_y=$((sy + sh / 2))
xdotool mousemove --window "$wid" "$(at_percent 50)" "$slider_y"
sleep 0.3
before_drag=$(grep -c "retarget-studio: sketch " "$work/studio.log" || true)
xdotool mousedown 1
drag_start=$(date +%s.%N)
for x in $(seq "$(at_percent 50)" 4 "$(at_percent 80)"); do
  xdotool mousemove --window "$wid" "$x" "$slider_y"
  sleep 0.03
done
# Still holding it: a sketch shows the new size (however loaded the machine, one comes).
for _ in $(seq 1 300); do
  (( $(grep -c "retarget-studio: sketch " "$work/studio.log" || true) > before_drag )) && break
  sleep 0.2
done
sleep 0.3
[[ -n "${E2E_SHOTS:-}" ]] && import -window root "$E2E_SHOTS/drag.png"
sleep 1.2
xdotool mouseup 1
drag_s=$(awk -v s="$drag_start" -v e="$(date +%s.%N)" 'BEGIN {printf "%.1f", e - s}')
sketches=$(( $(grep -c "retarget-studio: sketch " "$work/studio.log" || true) - before_drag ))
(( sketches >= 1 )) || fail "no sketch while the slider was held"
echo "e2e: $sketches sketches during a $drag_s s drag; the last: $(grep "retarget-studio: sketch " "$work/studio.log" | tail -1)"
# The synthesized preview of the new size follows.
e2e_wait_log_line "retarget-studio: preview [0-9]*x[0-9]* ready" 2 240
grep "retarget-studio: preview" "$work/studio.log" | sed -n 2p | grep -qv "preview 640x853" ||
  fail "the preview after the drag still has the old size"
[[ -n "${E2E_SHOTS:-}" ]] && import -window root "$E2E_SHOTS/after_drag.png"
# The drag showed the result view; brushes paint on the photo's views (2: the T-mask overlay).
xdotool key 2
sleep 0.3

# Export (Ctrl+E, Enter): the full resolution renders in the background...
xdotool key ctrl+e
for _ in $(seq 1 6); do
  sleep 0.5
  xdotool key Return
  for _ in $(seq 1 25); do grep -q "at full resolution" "$work/studio.log" && break 2; sleep 0.2; done
done
# The size the drag left: the width changed, the height did not.
target=$(sed -n "s|^retarget-studio: exporting $work/big-retargeted.jpg at full resolution (\([0-9]*x[0-9]*\))$|\1|p" \
  "$work/studio.log" | head -1)
[[ -n "$target" ]] || fail "no full-resolution export started"
[[ "$target" != 3000x4000 && "$target" == *x4000 ]] || fail "the drag left the size at $target"
echo "e2e: export started after $(elapsed) s"
# ... while the editor stays usable: another stroke's preview comes before the export is done.
stroke_and_preview $((cy + 40)) 3
e2e_wait_log_line "retarget-studio: exported $work/big-retargeted.jpg" 1 600
preview_line=$(grep -n "retarget-studio: preview" "$work/studio.log" | sed -n 3p | cut -d: -f1)
export_line=$(grep -n "retarget-studio: exported" "$work/studio.log" | cut -d: -f1)
(( preview_line < export_line )) || fail "the third preview came only after the export finished"
size=$(identify -format "%wx%h" "$work/big-retargeted.jpg")
[[ "$size" == "$target" ]] || fail "the export is $size, expected $target"
echo "e2e: exported $size after $(elapsed) s"
kill $pid 2>/dev/null || true
wait $pid 2>/dev/null || true
grep "^stats:" "$work/studio.log" || true
[[ -n "${E2E_SHOTS:-}" ]] && cp "$work/studio.log" "$E2E_SHOTS/"
echo "e2e: OK in $(elapsed) s"
