# The set-up shared by the integration tests that run roomcast-editor over loopback. Not a
# test itself (tests/CMakeLists.txt leaves it out). A test sets its shell options, then
# sources it:   set -uo pipefail; . "$(dirname "$0")/lib.sh"
# On sourcing it sets BIN and SRC (from ROOMCAST_BIN_DIR and ROOMCAST_SOURCE_DIR, which it
# requires), TMP (a fresh folder), P1 and P2 (a random pair of ports: the editor's listen
# and HTTP) and the empty array pids; at exit the processes in pids get SIGTERM, up to
# 3 s to go, then SIGKILL, and TMP is removed. It sets no shell options.
BIN="${ROOMCAST_BIN_DIR:?}"
SRC="${ROOMCAST_SOURCE_DIR:?}"
TMP="$(mktemp -d)"
pids=()
cleanup() {
  local pid alive
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null; done
  for _ in $(seq 1 30); do
    alive=0
    for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ $alive = 0 ] && break
    sleep 0.1
  done
  for pid in "${pids[@]}"; do kill -KILL "$pid" 2>/dev/null; done
  rm -rf "$TMP"
}
trap cleanup EXIT
# fail MESSAGE: print it and the tail of every log in TMP, exit 1.
fail() { echo "FAIL: $*"; for f in "$TMP"/*.log; do echo "== $f"; tail -n 15 "$f"; done; exit 1; }

# require_programs NAME...: skip (exit 77) unless each program is built in BIN.
require_programs() {
  local p
  for p in "$@"; do
    [ -x "$BIN/$p" ] || { echo "SKIP: $p not built"; exit 77; }
  done
}
# require_tools COMMAND...: skip (exit 77) unless each command is on the PATH.
require_tools() {
  local c
  for c in "$@"; do
    command -v "$c" >/dev/null || { echo "SKIP: $c missing"; exit 77; }
  done
}

P1=$((20000 + RANDOM % 20000)); P2=$((P1 + 1))
# make_room [SED_ARG...]: TMP/room.yaml, the classroom with the editor on P1 (listen) and P2
# (http), then the test's own sed expressions (-e ...) applied after those two.
make_room() {
  sed -e "s/listen: 127.0.0.1:7700/listen: 127.0.0.1:$P1/" -e "s/http: 127.0.0.1:8080/http: 127.0.0.1:$P2/" \
    "$@" "$SRC/config/classroom.yaml" >"$TMP/room.yaml"
}

# start_editor [ARG...]: roomcast-editor on TMP/room.yaml without an injector (and ARGs) in
# the background, logging to TMP/editor.log; sets EDITOR_PID and waits up to 30 s for P1.
start_editor() {
  "$BIN/roomcast-editor" --config "$TMP/room.yaml" --injector none "$@" >"$TMP/editor.log" 2>&1 &
  EDITOR_PID=$!
  pids+=($EDITOR_PID)
  for _ in $(seq 1 300); do
    (exec 3<>/dev/tcp/127.0.0.1/$P1) 2>/dev/null && break
    kill -0 $EDITOR_PID 2>/dev/null || fail "editor exited at start"
    sleep 0.1
  done
}
# pairing_code [N]: the code of the editor's Nth pairing window (default 1), from the line
# "pairing code CODE valid ..." it prints on standard output (TMP/editor.log) when a window
# opens (--pair-window, SIGUSR1, the dashboard); waits up to 5 s, fails without one.
pairing_code() {
  local c
  for _ in $(seq 1 50); do
    c=$(sed -n 's/^pairing code \([0-9]\{6\}\) valid .*/\1/p' "$TMP/editor.log" | sed -n "${1:-1}p")
    [ -n "$c" ] && { echo "$c"; return 0; }
    sleep 0.1
  done
  fail "the editor printed no code for pairing window ${1:-1}"
}
# stop_editor: SIGTERM; fails unless the editor exits with 0 within 5 s.
stop_editor() {
  local rc
  kill -TERM $EDITOR_PID
  for _ in $(seq 1 50); do kill -0 $EDITOR_PID 2>/dev/null || break; sleep 0.1; done
  kill -0 $EDITOR_PID 2>/dev/null && fail "editor still running 5 s after SIGTERM"
  wait $EDITOR_PID; rc=$?
  [ $rc -eq 0 ] || fail "editor exit code $rc after SIGTERM"
}

# jq_py EXPR: print the Python expression EXPR of the JSON on stdin, bound to s.
jq_py() { python3 -c "import json,sys; s=json.load(sys.stdin); print($1)"; }
