#!/bin/bash
# End-to-end test of retarget-studio: starts the real program under Xvfb on a copy of a sample
# photo, paints one T-mask stroke with real pointer events, runs (R), saves the session (Ctrl+S),
# exports (Ctrl+E, Enter), captures the screen, paints a second stroke and checks that Ctrl+Q and
# opening another photo ask before losing it, saves, opens the export, quits (Ctrl+Q), and checks
# what it saved and drew.
#
#   e2e_studio.sh STUDIO SAMPLE      (ctest runs it; exit 77 = skipped: tools missing)
#
# The run uses a small, fast job (the 500x281 sample, 80% width, multiop) so
# it finishes in seconds on a 2-core CI machine with llvmpipe.
set -euo pipefail
source "$(dirname "$0")/e2e_lib.sh"

if [[ "${1:-}" != "--inner" ]]; then
  e2e_under_xvfb "$0" "$1" "$2" import identify convert
  echo "e2e: ${SECONDS} s in total, Xvfb start-up included"
  if [[ $status -ne 0 && -f "$work/studio.log" ]]; then echo "--- studio log"; cat "$work/studio.log"; fi
  # E2E_ARTIFACTS=DIR keeps the screen capture, the session, the export and the log.
  if [[ -n "${E2E_ARTIFACTS:-}" ]]; then mkdir -p "$E2E_ARTIFACTS" && cp "$work"/*.png "$work"/*.json "$work"/*.jpg "$work"/studio.log "$E2E_ARTIFACTS"/ 2>/dev/null || true; fi
  exit $status
fi

# ---- inside Xvfb ------------------------------------------------------------------------------
studio=$2 work=$3
# Keep the user's recent files and recovery copies out of it (one folder, first in the file browser).
export XDG_CONFIG_HOME="$work/config" XDG_STATE_HOME="$work/config/state"
fail() { echo "FAIL: $*"; exit 1; }
t0=$(date +%s)
elapsed() { echo $(( $(date +%s) - t0 )); }

"$studio" "$work/photo.jpg" --width 80% --method multiop --window 1200x760 --stats >"$work/studio.log" 2>&1 &
pid=$!
trap 'kill $pid 2>/dev/null || true' EXIT

e2e_find_window $pid

wait_file() {
  for _ in $(seq 1 $(($2 * 5))); do [[ -s "$1" ]] && return 0; sleep 0.2; done
  fail "$1 was not written"
}

e2e_wait_title "analysis ready" 120
echo "e2e: analysis ready after $(elapsed) s"

# The canvas lies between the 300-px tool panel and the 330-px engine panel; the photo is fitted
# into its middle. Paint a horizontal stroke across the photo's centre with the default brush
# (T-mask add), as a person would: press, move in steps, release.
eval "$(xdotool getwindowgeometry --shell "$wid")"
cx=$((300 + (WIDTH - 630) / 2)) cy=$((HEIGHT / 2))
e2e_paint "$wid" $((cx - 120)) $((cx + 120)) "$cy" 8
sleep 0.3

xdotool key r
e2e_wait_title "result ready" 120
echo "e2e: result ready after $(elapsed) s"

xdotool key ctrl+s
wait_file "$work/photo.jpg.retarget.json" 20
# Enter exports once the dialog is up: on a loaded machine it may come after the first Enter.
xdotool key ctrl+e
for _ in $(seq 1 6); do
  sleep 0.5
  xdotool key Return
  for _ in $(seq 1 25); do [[ -s "$work/photo-retargeted.jpg" ]] && break 2; sleep 0.2; done
done
wait_file "$work/photo-retargeted.jpg" 30
echo "e2e: session saved and photo exported after $(elapsed) s"

import -window root "$work/screen.png"

# A second stroke, unsaved: Ctrl+Q must ask instead of quitting; Escape keeps the editor open;
# once saved, Ctrl+Q quits.
e2e_paint "$wid" $((cx - 60)) $((cx + 60)) $((cy + 40))
sleep 0.5
xdotool key ctrl+q
sleep 2
kill -0 $pid 2>/dev/null || fail "Ctrl+Q quit without asking although a stroke was unsaved"
xdotool key Escape
sleep 0.5
kill -0 $pid 2>/dev/null || fail "the program quit although the question was cancelled"
# Opening another photo (the export, second in the file browser's list, after the config folder)
# must ask too; cancelled, the edited photo stays. Once saved, it opens without a question.
open_export() {
  xdotool key ctrl+o
  sleep 1
  xdotool mousemove --window "$wid" $((WIDTH / 2 - 270)) $((HEIGHT / 2 - 132))
  sleep 0.3
  xdotool click --repeat 2 --delay 80 1
}
open_export
sleep 4  # the export (400 px) opens in well under a second when nothing asks
[[ "$(xdotool getwindowname "$wid")" == "photo.jpg*"* ]] || fail "another photo opened without asking although a stroke was unsaved"
xdotool key Escape
sleep 0.5
xdotool key ctrl+s
e2e_wait_log_line "saved session" 2 20
# The file browser may open after the click on a loaded machine: close it and try again.
for _ in $(seq 1 4); do
  open_export
  for _ in $(seq 1 50); do [[ "$(xdotool getwindowname "$wid")" == *"photo-retargeted.jpg"* ]] && break 2; sleep 0.2; done
  xdotool key Escape
  sleep 0.5
done
e2e_wait_title "photo-retargeted.jpg" 60
xdotool key ctrl+q
for _ in $(seq 1 50); do kill -0 $pid 2>/dev/null || break; sleep 0.2; done
kill -0 $pid 2>/dev/null && fail "the program did not quit on Ctrl+Q"
wait $pid || fail "the program exited with status $?"
trap - EXIT

# ---- checks -----------------------------------------------------------------------------------
session="$work/photo.jpg.retarget.json"
strokes=$(grep -c '"tool"' "$session" || true)
[[ "$strokes" == 2 ]] || fail "the session holds $strokes strokes, expected 2: $(cat "$session")"
grep -q '"tmask_add"' "$session" || fail "the stroke is not a T-mask brush stroke"
points=$(tr -d ' \n' <"$session" | grep -o '"points":\[\[[^]]*\]\(,\[[^]]*\]\)*\]' | grep -o '\],\[' | wc -l)
(( points >= 3 )) || fail "the stroke has only $((points + 1)) points"
grep -q '"method": "multiop"' "$session" || fail "the session lost the method"
grep -q '"width": 400' "$session" || fail "the session lost the target width"

size=$(identify -format '%w %h' "$work/photo-retargeted.jpg")
[[ "$size" == "400 281" ]] || fail "the export is $size, expected 400 281 (80% of 500x281's width, the height kept)"

colours=$(identify -format '%k' "$work/screen.png")
(( colours > 2000 )) || fail "the screen has only $colours colours: blank?"
# The canvas must show the photo, not a flat background: its middle region varies.
stddev=$(convert "$work/screen.png" -crop 300x160+$((cx - 150))+$((cy - 80)) -colorspace Gray -format '%[fx:standard_deviation]' info:)
awk -v s="$stddev" 'BEGIN { exit !(s > 0.03) }' || fail "the canvas looks flat (stddev $stddev)"

grep '^stats:' "$work/studio.log" || true
echo "e2e: OK ($strokes stroke, $((points + 1)) points, export $size, $colours colours, canvas stddev $stddev) in $(elapsed) s"
