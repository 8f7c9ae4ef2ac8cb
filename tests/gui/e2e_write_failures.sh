#!/bin/bash
# Write failures in the editor, end to end under Xvfb: an export into a missing folder, an export
# past the file-size limit (`ulimit -f`) and one that would replace an existing file there, and a
# session save past the limit. Each says so once (a dialog, and a line on stderr), exits the
# scripted run with 1 where it is one, leaves no partial or temporary file and never touches the
# existing file.
#
#   e2e_write_failures.sh STUDIO SAMPLE      (ctest runs it; exit 77 = skipped: tools missing)
set -euo pipefail
source "$(dirname "$0")/e2e_lib.sh"

if [[ "${1:-}" != "--inner" ]]; then
  e2e_under_xvfb "$0" "$1" "$2"
  exit $status
fi

studio=$2 work=$3
export XDG_CONFIG_HOME="$work/config" XDG_STATE_HOME="$work/config/state"
fail() { echo "FAIL: $*"; [[ -f "$work/log" ]] && cat "$work/log"; exit 1; }
only_files() {  # the folder holds exactly these names
  local have
  have=$(cd "$work" && ls | grep -v -e '^config$' -e '^log$' | sort | tr '\n' ' ')
  [[ "$have" == "$1" ]] || fail "$2: the folder holds \"$have\", expected \"$1\""
}
export_run() {  # export_run LIMIT_KB TARGET [extra args]: the editor's scripted export
  local limit=$1 target=$2
  shift 2
  status=0
  (ulimit -f "$limit"; exec "$studio" "$work/photo.jpg" --width 200% --method scale --window 900x600 \
    --export "$target" --quit-after-export "$@") >"$work/log" 2>&1 || status=$?
}

export_run unlimited "$work/missing/out.png"
[[ $status == 1 ]] || fail "an export into a missing folder exited with $status"
[[ $(grep -c "export failed" "$work/log") == 1 ]] || fail "no single 'export failed' line for a missing folder"
only_files "photo.jpg " "missing folder"

export_run 64 "$work/out.png"
[[ $status == 1 ]] || fail "an export past the file-size limit exited with $status"
grep -q "export failed.*File too large" "$work/log" || fail "the file-size limit was not reported"
only_files "photo.jpg " "file-size limit"

echo "earlier" >"$work/out.png"
export_run 64 "$work/out.png" --overwrite
[[ $status == 1 ]] || fail "a replacing export past the file-size limit exited with $status"
[[ "$(cat "$work/out.png")" == "earlier" ]] || fail "the failed export touched the existing file"
only_files "out.png photo.jpg " "replacing export"
rm "$work/out.png"

# A session save past the limit (0: nothing can be written): the editor says so and stays open.
# Its output goes through a pipe: the limit holds for files, and the log is one.
mkfifo "$work/pipe"
cat "$work/pipe" >"$work/log" &
(ulimit -f 0; exec "$studio" "$work/photo.jpg" --method scale --window 900x600) >"$work/pipe" 2>&1 &
pid=$!
trap 'kill $pid 2>/dev/null || true' EXIT
for _ in $(seq 1 100); do grep -q "opened" "$work/log" && break; sleep 0.2; done
grep -q "opened" "$work/log" || fail "the editor did not open the photo"
sleep 1
xdotool key ctrl+s
for _ in $(seq 1 50); do grep -q "cannot save the session" "$work/log" && break; sleep 0.2; done
grep -q "cannot save the session.*File too large" "$work/log" || fail "the failed session save was not reported"
kill -0 $pid || fail "the editor died on a failed save"
kill -TERM $pid
wait $pid || true
trap - EXIT
rm "$work/pipe"
only_files "photo.jpg " "session save"
echo "e2e write failures: OK in ${SECONDS} s"
