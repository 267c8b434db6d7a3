#!/usr/bin/env bash
# The phone as the handheld, end to end: under a private Xvfb, the editor (XTest injector)
# serves /handheld; headless Chromium with a fake camera playing a clip this test makes (an
# opencv-doc photograph whose view pans right by 3 px a frame) opens the pairing URL with the
# code, pairs, authenticates over the WebSocket and runs the WebAssembly engine in its Web
# Worker: the real X pointer moves right (xdotool getmouselocation), a press on the page's
# left area clicks (a ButtonPress on the root window, seen by xev), and once the dashboard
# revoked the device the page is refused and the pointer stays still. Prints the page's size,
# load time and engine time in Chromium. Skips (77) without Xvfb, xdotool, xev, chromium,
# ffmpeg, node, opencv-doc or the engine's WebAssembly.
set -uo pipefail
. "$(dirname "$0")/lib.sh"
require_programs roomcast-editor
require_tools Xvfb xdotool xev chromium ffmpeg node curl protoc xxd
image=/usr/share/doc/opencv-doc/examples/data/graf1.png
[ -f "$image" ] || { echo "SKIP: opencv-doc is not installed"; exit 77; }

for n in $(seq 150 199); do
  [[ -e /tmp/.X$n-lock || -e /tmp/.X11-unix/X$n ]] || { DISP=":$n"; break; }
done
[ -n "${DISP:-}" ] || { echo "SKIP: no free X display number"; exit 77; }
Xvfb "$DISP" -screen 0 1280x1024x24 -nolisten tcp -noreset >"$TMP/xvfb.log" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [ -e "/tmp/.X11-unix/X${DISP#:}" ] && break; sleep 0.1; done
export DISPLAY=$DISP

make_room
# As start_editor, with the XTest injector on the private display.
"$BIN/roomcast-editor" --config "$TMP/room.yaml" --injector xtest --devices-file "$TMP/paired" \
  >"$TMP/editor.log" 2>&1 &
EDITOR_PID=$!
pids+=($EDITOR_PID)
for _ in $(seq 1 300); do
  (exec 3<>/dev/tcp/127.0.0.1/$P2) 2>/dev/null && break
  kill -0 $EDITOR_PID 2>/dev/null || fail "editor exited at start"
  sleep 0.1
done
base="http://127.0.0.1:$P2"
curl -sf -o /dev/null "$base/handheld" || fail "the editor serves no phone page at /handheld"
curl -sf -o /dev/null "$base/handheld/roomcast_motion.wasm" ||
  { echo "SKIP: this editor was built without the engine's WebAssembly (emscripten)"; exit 77; }
bytes=0
for f in "" /envelope.js /handheld.js /engine_worker.js /roomcast_motion.js /roomcast_motion.wasm; do
  bytes=$((bytes + $(curl -sf "$base/handheld$f" | wc -c)))
done
echo "page: $bytes bytes with the WebAssembly"

# 150 frames of 320x240: the view moves right over the photograph, 3 px a frame.
ffmpeg -loglevel error -loop 1 -i "$image" -vf "scale=1000:750,crop=320:240:40+3*n:250" \
  -frames:v 150 -pix_fmt yuv420p -r 30 "$TMP/pan.y4m" || fail "ffmpeg made no clip"

# The WebSocket without the page: a hello and a motion vector without authentication are
# refused (Error ERROR_AUTH, closed) and move nothing, as on the TCP port; bytes that are no Envelope get ERROR_MALFORMED;
# a foreign Origin is refused before the upgrade.
ws() { node "$SRC/tests/integration/ws_send.js" "ws://127.0.0.1:$P2/handheld/ws" "$@"; }
decode() { xxd -r -p | protoc --proto_path="$SRC/proto" --decode=roomcast.v1.Envelope "$SRC/proto/roomcast.proto"; }
xdotool mousemove 400 500
vector=$(echo 'motion_vector { seq: 1 dx_px: 50 confidence: 1 }' |
  protoc --proto_path="$SRC/proto" --encode=roomcast.v1.Envelope "$SRC/proto/roomcast.proto" | xxd -p | tr -d '\n')
hello=$(echo 'handheld_hello { protocol_version: 2 device_id: "intruder" mode: "mouse" }' |
  protoc --proto_path="$SRC/proto" --encode=roomcast.v1.Envelope "$SRC/proto/roomcast.proto" | xxd -p | tr -d '\n')
out=$(ws "$base" "$hello" "$vector")
echo "$out" | head -n 1 | decode | grep -q "code: ERROR_AUTH" || fail "an unauthenticated vector was not refused: $out"
echo "$out" | grep -q "^closed" || fail "the unauthenticated session was not closed: $out"
[ "$(xdotool getmouselocation --shell | sed -n 's/^X=//p')" = 400 ] || fail "an unauthenticated vector moved the pointer"
out=$(ws "$base" "ffffffff")
echo "$out" | head -n 1 | decode | grep -q "code: ERROR_MALFORMED" || fail "a malformed message was not refused: $out"
[ "$(ws "http://evil.example" "$vector")" = "refused 403" ] || fail "a foreign Origin was not refused"
echo "WebSocket: unauthenticated vector refused (ERROR_AUTH), malformed refused, foreign Origin 403"

kill -USR1 $EDITOR_PID
code=$(pairing_code 1)
xdotool mousemove 400 500
cdp=$((P2 + 1))
chromium --headless=new --no-sandbox --disable-gpu --use-fake-ui-for-media-stream \
  --use-fake-device-for-media-stream --use-file-for-fake-video-capture="$TMP/pan.y4m" \
  --user-data-dir="$TMP/chrome" --remote-debugging-port=$cdp \
  "$base/handheld#code=$code" >"$TMP/chromium.log" 2>&1 &
pids+=($!)
page() { node "$SRC/tests/integration/cdp.js" $cdp eval "$1" 2>/dev/null; }
for _ in $(seq 150); do
  [ "$(page 'window.roomcastPage && roomcastPage.state')" = '"controlling"' ] && break
  sleep 0.2
done
[ "$(page 'roomcastPage.state')" = '"controlling"' ] ||
  fail "the page is not controlling: $(page 'roomcastPage.state + \": \" + document.getElementById(\"info\").textContent')"
echo "page paired and controlling; load $(page 'Math.round(performance.getEntriesByType("navigation")[0].loadEventEnd)') ms"

# The pointer may have reached the right edge already: back to the left, then watch.
xdotool mousemove 100 500
x0=$(xdotool getmouselocation --shell | sed -n 's/^X=//p')
sleep 1
x1=$(xdotool getmouselocation --shell | sed -n 's/^X=//p')
echo "pointer x $x0 -> $x1 in 1 s (the camera pans right)"
[ $((x1 - x0)) -gt 50 ] || fail "the pointer did not move right: $x0 -> $x1"
page 'JSON.stringify({frames: roomcastPage.stats.frames, sent: roomcastPage.stats.sent, simd: roomcastPage.simd,
  p50: roomcastPage.stats.engineMs.slice().sort((a, b) => a - b)[Math.floor(roomcastPage.stats.engineMs.length / 2)],
  p99: roomcastPage.stats.engineMs.slice().sort((a, b) => a - b)[Math.floor(roomcastPage.stats.engineMs.length * 0.99)]})' |
  sed 's/^/engine in Chromium (ms): /'
# Frame to pointer in two measured parts: in the page, the frame drawn from the camera to its
# vector handed to the WebSocket; in the editor, the vector received to injected
# (handhelds.latency_us). The loopback WebSocket between them is not measured.
page 'JSON.stringify((() => { const s = roomcastPage.stats.sendMs.slice().sort((a, b) => a - b);
  return {p50: s[Math.floor(s.length / 2)], p99: s[Math.floor(s.length * 0.99)], n: s.length}; })())' |
  sed 's/^/page: frame drawn -> vector sent (ms): /'
curl -sf "$base/api/state" | python3 -c 'import json, sys; l = json.load(sys.stdin)["handhelds"]["latency_us"]; print("editor: vector received -> injected (us): p50 %.0f p99 %.0f (%d)" % (l["p50"], l["p99"], l["count"]))'

# A press on the left area: one click on the window under the pointer (the root).
xev -root -event button >"$TMP/xev.log" 2>&1 &
pids+=($!)
sleep 0.5
node "$SRC/tests/integration/cdp.js" $cdp press '#left' 400 || fail "cdp press failed"
sleep 1
grep -q "ButtonPress" "$TMP/xev.log" || fail "the page's left area clicked nothing"
echo "left area: $(grep -c ButtonPress "$TMP/xev.log") button press(es) on the X display"

# Revoked: the editor closes the page's session and refuses its token; the pointer stays.
id=$(page 'roomcastPage.deviceId' | tr -d '"')
curl -sf -X POST -H "X-Requested-With: roomcast" "$base/api/handhelds/$id/revoke" >/dev/null ||
  fail "revoking $id failed"
for _ in $(seq 50); do
  [ "$(page 'roomcastPage.state')" = '"refused"' ] && break
  sleep 0.2
done
[ "$(page 'roomcastPage.state')" = '"refused"' ] || fail "the revoked page is not refused: $(page 'roomcastPage.state')"
x2=$(xdotool getmouselocation --shell | sed -n 's/^X=//p')
sleep 2
x3=$(xdotool getmouselocation --shell | sed -n 's/^X=//p')
[ "$x2" = "$x3" ] || fail "the pointer moved after the revoke: $x2 -> $x3"
echo "revoked page refused ($(page 'document.getElementById("info").textContent')); pointer still at $x3"
echo "PASS: the phone page moves and clicks the pointer, a revoked one nothing"
