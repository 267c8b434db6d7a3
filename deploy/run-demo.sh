#!/usr/bin/env bash
# The embedded demo: installs what is missing, builds roomcast, then runs the whole system on
# this machine over loopback TCP with config/classroom.yaml: the editor, one synthetic
# worker per camera of the room (and a synthetic handheld once roomcast-handheld exists).
# The editor enrols the person from the synthetic classroom's ground truth by itself (the
# room names no tracker.models), so nothing else needs preparing. Everything authenticates
# as in a real room: the demo makes a room secret ($OUT/room.key, mode 0600) that the editor
# and the workers share, and pairs the handheld with the code of the pairing window the
# editor opens at start (--pair-window prints it on standard output; only while the handheld
# is not paired yet; token in $OUT/handheld.token, paired devices in $OUT/paired-handhelds). Prints the dashboard URL;
# Ctrl-C stops everything cleanly.
#
# Environment: ROOMCAST_DEMO_CONFIG (room file), ROOMCAST_DEMO_SEED (scene seed, default 1),
# ROOMCAST_DEMO_DURATION_S (stop by itself after this many seconds; default: until Ctrl-C),
# ROOMCAST_DEMO_NO_BUILD=1 (use the existing build), ROOMCAST_DEMO_INJECTOR (pointer
# injector for the handheld, default none), plus common.sh's ROOMCAST_BUILD_DIR.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
if [ "${ROOMCAST_DEMO_NO_BUILD:-0}" != 1 ]; then
  roomcast_install_packages
  roomcast_build
fi
BIN="$ROOMCAST_BUILD_DIR/bin"
CONFIG="$(realpath "${ROOMCAST_DEMO_CONFIG:-$ROOMCAST_ROOT/config/classroom.yaml}")"
SEED="${ROOMCAST_DEMO_SEED:-1}"
OUT="${ROOMCAST_DEMO_DIR:-$ROOMCAST_ROOT/build/demo}"
LOGS="$OUT/logs"
mkdir -p "$LOGS"

for prog in roomcast-editor roomcast-worker; do
  [ -x "$BIN/$prog" ] || { echo "roomcast demo: $BIN/$prog was not built" >&2; exit 1; }
done

# host:port values and camera ids straight from the room file (the editor validates it).
yaml_endpoint() { sed -n "s/^[[:space:]]*$1:[[:space:]]*\([^[:space:]#]*\).*/\1/p" "$CONFIG" | head -n1; }
LISTEN="$(yaml_endpoint listen)"; LISTEN="${LISTEN:-0.0.0.0:7700}"
HTTP="$(yaml_endpoint http)"; HTTP="${HTTP:-127.0.0.1:8080}"
EDITOR="127.0.0.1:${LISTEN##*:}"
CAMERAS=$(sed -n 's/^[[:space:]]*-[[:space:]]*id:[[:space:]]*\([^[:space:]#]*\).*/\1/p' "$CONFIG")

pids=()
names=()
stopping=0
stop_all() {
  [ "$stopping" = 1 ] && return
  stopping=1
  trap - INT TERM
  echo
  echo "roomcast demo: stopping ..."
  # Workers and handheld first, then the editor; SIGTERM is a clean stop for each.
  local i
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do kill -TERM "${pids[$i]}" 2>/dev/null || true; done
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    local n=0
    while kill -0 "${pids[$i]}" 2>/dev/null && [ $n -lt 50 ]; do sleep 0.1; n=$((n + 1)); done
    if kill -0 "${pids[$i]}" 2>/dev/null; then
      echo "roomcast demo: ${names[$i]} did not stop in 5 s, killing it"
      kill -KILL "${pids[$i]}" 2>/dev/null || true
    fi
    wait "${pids[$i]}" 2>/dev/null || true
  done
  echo "roomcast demo: stopped (logs in $LOGS)"
}
trap 'stop_all; exit 130' INT
trap 'stop_all; exit 143' TERM
trap 'stop_all' EXIT

start() {  # name, log file, command...
  local name=$1 log=$2
  shift 2
  "$@" </dev/null >"$log" 2>&1 &
  pids+=($!)
  names+=("$name")
}

# The room secret: made once, kept for later runs (workers on other hosts would get a copy).
KEY="$OUT/room.key"
if [ ! -s "$KEY" ]; then
  (umask 077 && head -c 32 /dev/urandom | base64 >"$KEY")
  echo "roomcast demo: made the room secret $KEY"
fi
chmod 600 "$KEY"
DEVICES="$OUT/paired-handhelds"
TOKEN="$OUT/handheld.token"

# Pairing is closed unless asked: a window at start while the handheld is not paired yet.
PAIR_WINDOW=()
if [ -x "$BIN/roomcast-handheld" ] && { [ ! -s "$TOKEN" ] || ! grep -q "^demo-handheld " "$DEVICES" 2>/dev/null; }; then
  PAIR_WINDOW=(--pair-window)
fi
# The synthetic handheld would move this machine's real pointer: the demo shows it on the
# dashboard only, unless ROOMCAST_DEMO_INJECTOR=auto|uinput|xtest asks for a real injector.
start editor "$LOGS/editor.log" "$BIN/roomcast-editor" --config "$CONFIG" --injector "${ROOMCAST_DEMO_INJECTOR:-none}" \
  --secret-file "$KEY" --devices-file "$DEVICES" "${PAIR_WINDOW[@]}"
# Wait until the editor accepts connections (it enrols the models first: a few seconds).
for _ in $(seq 1 300); do
  (exec 3<>"/dev/tcp/${EDITOR%:*}/${EDITOR##*:}") 2>/dev/null && break
  kill -0 "${pids[0]}" 2>/dev/null || { echo "roomcast demo: the editor failed to start:" >&2; tail -n 20 "$LOGS/editor.log" >&2; exit 1; }
  sleep 0.1
done
for cam in $CAMERAS; do
  start "worker $cam" "$LOGS/worker-$cam.log" "$BIN/roomcast-worker" --editor "$EDITOR" --camera "$cam" \
    --source "synthetic:$CONFIG?camera=$cam&seed=$SEED" --secret-file "$KEY"
done
HANDHELD=""
if [ -x "$BIN/roomcast-handheld" ]; then
  HANDHELD=" and a synthetic handheld"
  PAIR=()
  if [ ${#PAIR_WINDOW[@]} -gt 0 ]; then
    # Not paired yet (or the editor forgot it): take the code of --pair-window's window.
    CODE=""
    for _ in $(seq 1 50); do
      CODE=$(sed -n 's/^pairing code \([0-9]\{6\}\) valid .*/\1/p' "$LOGS/editor.log" | tail -n1)
      [ -n "$CODE" ] && break
      sleep 0.1
    done
    [ -n "$CODE" ] || { echo "roomcast demo: the editor printed no pairing code" >&2; exit 1; }
    rm -f "$TOKEN"
    PAIR=(--pair "$CODE")
    echo "roomcast demo: pairing the synthetic handheld with code $CODE"
  fi
  start handheld "$LOGS/handheld.log" "$BIN/roomcast-handheld" --editor "$EDITOR" --source "synthetic:" --no-keys \
    --device-id demo-handheld --name "demo handheld" --token-file "$TOKEN" "${PAIR[@]}"
fi

echo
echo "roomcast demo is running: $(echo $CAMERAS | wc -w) synthetic cameras$HANDHELD."
echo "  dashboard   http://$HTTP/"
echo "  programme   http://$HTTP/stream.mjpg      (ffplay, VLC, OBS, a browser)"
echo "  one camera  http://$HTTP/cameras/cam1/stream.mjpg"
echo "  state       http://$HTTP/api/state        metrics: http://$HTTP/metrics"
echo "  logs        $LOGS"
echo "Press Ctrl-C to stop."

deadline=""
[ -n "${ROOMCAST_DEMO_DURATION_S:-}" ] && deadline=$((SECONDS + ROOMCAST_DEMO_DURATION_S))
while :; do
  for i in "${!pids[@]}"; do
    if ! kill -0 "${pids[$i]}" 2>/dev/null; then
      echo "roomcast demo: ${names[$i]} exited; see $LOGS" >&2
      tail -n 5 "$LOGS/$( [ "$i" = 0 ] && echo editor || echo "${names[$i]}" | sed 's/worker /worker-/')".log >&2 2>/dev/null || true
      exit 1
    fi
  done
  if [ -n "$deadline" ] && [ $SECONDS -ge "$deadline" ]; then exit 0; fi
  sleep 0.5
done
