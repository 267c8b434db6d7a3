#!/usr/bin/env bash
# The mouse service as a user would see it: under a private Xvfb, a scripted handheld
# session (roomcast-mouse-check, XTest injector) moves the real X pointer by the expected
# amount (read back with XQueryPointer), the envelope clips a spike, clicks and the wheel
# arrive on a listener window, and the watchdog releases a held button after 500 ms of
# silence. Skips (77) when Xvfb or the tool is missing.
set -euo pipefail
BIN=${ROOMCAST_BIN_DIR:?ROOMCAST_BIN_DIR not set}
SRC=${ROOMCAST_SOURCE_DIR:?ROOMCAST_SOURCE_DIR not set}
TOOL="$BIN/roomcast-mouse-check"
command -v Xvfb >/dev/null || { echo "SKIP: Xvfb not installed (package xvfb)"; exit 77; }
[[ -x "$TOOL" ]] || { echo "SKIP: $TOOL not built"; exit 77; }

# A free display number: no lock file and no socket.
for n in $(seq 90 140); do
  [[ -e /tmp/.X$n-lock || -e /tmp/.X11-unix/X$n ]] || { DISP=":$n"; break; }
done
[[ -n "${DISP:-}" ]] || { echo "SKIP: no free X display number"; exit 77; }

LOG=$(mktemp)
Xvfb "$DISP" -screen 0 1280x1024x24 -nolisten tcp -noreset >"$LOG" 2>&1 &
XVFB=$!
trap 'kill $XVFB 2>/dev/null; wait $XVFB 2>/dev/null; rm -f "$LOG"' EXIT
for _ in $(seq 50); do
  [[ -e /tmp/.X11-unix/X${DISP#:} ]] && break
  kill -0 $XVFB 2>/dev/null || { echo "FAIL: Xvfb exited:"; cat "$LOG"; exit 1; }
  sleep 0.1
done

rc=0
DISPLAY="$DISP" "$TOOL" --config "$SRC/config/classroom.yaml" --rate-hz 100 || rc=$?
if [[ $rc -ne 0 ]]; then echo "FAIL: roomcast-mouse-check exited $rc"; exit 1; fi

echo "PASS: mouse service under Xvfb"
