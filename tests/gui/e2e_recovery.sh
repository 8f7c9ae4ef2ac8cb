#!/bin/bash
# Crash recovery, end to end: starts retarget-studio under Xvfb on a copy of a sample photo,
# paints a stroke with real pointer events, waits for the recovery copy, kills the editor with
# SIGKILL, starts it again on the same photo, accepts the offer to restore (Enter), saves the
# session (Ctrl+S) and checks that the stroke is in it and the recovery copy is gone; then paints
# a second stroke, stops the editor with SIGTERM and checks the copy holds both.
#
#   e2e_recovery.sh STUDIO SAMPLE      (ctest runs it; exit 77 = skipped: tools missing)
set -euo pipefail
source "$(dirname "$0")/e2e_lib.sh"

if [[ "${1:-}" != "--inner" ]]; then
  e2e_under_xvfb "$0" "$1" "$2"
  if [[ $status -ne 0 ]]; then
    for log in "$work"/studio*.log; do [[ -f "$log" ]] && { echo "--- $log"; cat "$log"; }; done
  fi
  exit $status
fi

# ---- inside Xvfb ------------------------------------------------------------------------------
studio=$2 work=$3
export XDG_CONFIG_HOME="$work/config" XDG_STATE_HOME="$work/state"
recovery_dir="$work/state/retarget-studio/recovery"
fail() { echo "FAIL: $*"; exit 1; }
pid=""
trap '[[ -n "$pid" ]] && kill $pid 2>/dev/null || true' EXIT

start() {
  "$studio" "$work/photo.jpg" --method multiop --window 1200x760 >"$work/$1" 2>&1 &
  pid=$!
  e2e_find_window $pid
}
wait_log() {
  for _ in $(seq 1 $(($3 * 5))); do
    grep -q "$2" "$work/$1" && return 0
    kill -0 $pid 2>/dev/null || fail "the program exited while waiting for \"$2\""
    sleep 0.2
  done
  fail "$1 never said \"$2\""
}

start studio1.log
wait_log studio1.log "opened" 60
sleep 1
eval "$(xdotool getwindowgeometry --shell "$wid")"
cx=$((300 + (WIDTH - 630) / 2)) cy=$((HEIGHT / 2))
e2e_paint "$wid" $((cx - 100)) $((cx + 100)) "$cy" 6
copy=""
for _ in $(seq 1 50); do
  copy=$(grep -l '"tool"' "$recovery_dir"/*.json 2>/dev/null | head -1 || true)
  [[ -n "$copy" ]] && break
  sleep 0.2
done
[[ -n "$copy" ]] || fail "no recovery copy of the stroke was written"
kill -9 $pid
wait $pid 2>/dev/null || true
[[ ! -e "$work/photo.jpg.retarget.json" ]] || fail "a session was saved although nobody asked"

start studio2.log
wait_log studio2.log "found unsaved changes (1 stroke(s))" 60
# Enter restores once the question is up: on a loaded machine it may come after the first Enter.
for _ in $(seq 1 5); do
  sleep 0.5
  xdotool key Return
  for _ in $(seq 1 15); do grep -q "restored" "$work/studio2.log" && break 2; sleep 0.2; done
done
wait_log studio2.log "restored 1 stroke(s)" 20
xdotool key ctrl+s
wait_log studio2.log "saved session" 20
session="$work/photo.jpg.retarget.json"
strokes=$(grep -c '"tool"' "$session" || true)
[[ "$strokes" == 1 ]] || fail "the saved session holds $strokes strokes, expected 1: $(cat "$session")"
sleep 0.5
[[ -z "$(ls -A "$recovery_dir" 2>/dev/null)" ]] || fail "the recovery copy outlived the save: $(ls "$recovery_dir")"
# A second stroke, then SIGTERM: the editor quits within a second with 143, and the recovery copy
# holds both strokes.
e2e_paint "$wid" $((cx - 60)) $((cx + 60)) $((cy + 40))
for _ in $(seq 1 50); do
  [[ "$(grep -c '"tool"' "$recovery_dir"/*.json 2>/dev/null || true)" == 2 ]] && break
  sleep 0.2
done
kill -TERM $pid
status=0
for _ in $(seq 1 10); do kill -0 $pid 2>/dev/null || break; sleep 0.2; done
kill -0 $pid 2>/dev/null && fail "the program did not stop within 2 s of SIGTERM"
wait $pid || status=$?
pid=""
[[ $status == 143 ]] || fail "SIGTERM gave exit status $status, expected 143"
copy=$(ls "$recovery_dir"/*.json 2>/dev/null | head -1 || true)
[[ -n "$copy" && "$(grep -c '"tool"' "$copy")" == 2 ]] || fail "after SIGTERM the recovery copy does not hold both strokes"
echo "e2e recovery: OK (stroke recovered after kill -9 and saved; both strokes kept through SIGTERM) in ${SECONDS} s"
