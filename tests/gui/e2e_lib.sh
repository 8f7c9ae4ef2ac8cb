# Shared by the editor's Xvfb tests (sourced, not run).

# e2e_under_xvfb SCRIPT STUDIO SAMPLE [TOOL...]: exits 77 (skipped) when xvfb-run, xdotool or a
# named tool is missing; else copies SAMPLE to $work/photo.jpg in a fresh $work (removed at exit)
# and runs `SCRIPT --inner STUDIO $work` in a virtual 1280x800 screen, leaving its status in
# $status.
e2e_under_xvfb() {
  local script=$1 studio=$2 sample=$3
  shift 3
  for tool in xvfb-run xdotool "$@"; do
    command -v "$tool" >/dev/null || { echo "SKIP: $tool not installed"; exit 77; }
  done
  [[ -x "$studio" ]] || { echo "FAIL: $studio is not built"; exit 1; }
  work=$(mktemp -d "${TMPDIR:-/tmp}/retarget-e2e.XXXXXX")
  trap 'rm -rf "$work"' EXIT
  cp "$sample" "$work/photo.jpg"
  status=0
  xvfb-run -a -s "-screen 0 1280x800x24" "$script" --inner "$studio" "$work" || status=$?
}

# e2e_paint WINDOW X0 X1 Y [SLOPE]: a stroke from X0 to X1 at height Y (rising by 1 px per SLOPE
# px when given), as a person paints it: press, move in steps of 10 px, release.
e2e_paint() {
  local wid=$1 x0=$2 x1=$3 y=$4 slope=${5:-0}
  xdotool mousemove --window "$wid" "$x0" "$y"
  sleep 0.3
  xdotool mousedown 1
  for x in $(seq $((x0 + 10)) 10 "$x1"); do
    xdotool mousemove --window "$wid" "$x" $((slope > 0 ? y + (x - x0) / slope : y))
    sleep 0.03
  done
  sleep 0.2
  xdotool mouseup 1
}

# e2e_find_window PID: sets $wid to the editor's window once it appears (20 s at most); fails (with
# the caller's `fail`) when the program exits first or no window comes.
e2e_find_window() {
  local pid=$1
  wid=""
  for _ in $(seq 1 100); do
    wid=$(xdotool search --name "Retarget Studio" 2>/dev/null | head -1 || true)
    [[ -n "$wid" ]] && return 0
    kill -0 "$pid" 2>/dev/null || fail "the program exited early"
    sleep 0.2
  done
  fail "no window appeared"
}

# e2e_wait_title TEXT SECONDS: waits until the window title (which shows the engine's state)
# contains TEXT; fails when the program ($pid) exits first or the time runs out. Uses $wid.
e2e_wait_title() {
  local want=$1 limit=$2
  for _ in $(seq 1 $((limit * 5))); do
    title=$(xdotool getwindowname "$wid" 2>/dev/null || true)
    [[ "$title" == *"$want"* ]] && return 0
    kill -0 "$pid" 2>/dev/null || fail "the program exited while waiting for \"$want\""
    sleep 0.2
  done
  fail "title never showed \"$want\" (last: \"$title\")"
}

# e2e_wait_log_line PATTERN COUNT SECONDS: waits until $work/studio.log holds COUNT lines matching
# PATTERN; fails when the program ($pid) exits first or the time runs out.
e2e_wait_log_line() {
  for _ in $(seq 1 $(($3 * 5))); do
    (( $(grep -c "$1" "$work/studio.log" || true) >= $2 )) && return 0
    kill -0 "$pid" 2>/dev/null || fail "the program exited while waiting for \"$1\""
    sleep 0.2
  done
  fail "the log never said \"$1\" $2 times"
}
