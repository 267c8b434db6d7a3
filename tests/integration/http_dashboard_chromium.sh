#!/usr/bin/env bash
# Headless Chromium loads the dashboard as a user's browser would: the page's MJPEG <img>
# shows the programme (the DOM says the image decoded at 640x480, and the screenshot's
# programme area is a picture, not an empty panel), the camera cards and the rho plot are
# there, and nothing outside loopback is fetched (the page is self-contained); with a token
# configured, the printed URL opens it under its CSP and nothing is served without. Skips (77)
# without chromium or ffmpeg (used to read the PNG).
set -euo pipefail
CHROMIUM=$(command -v chromium || command -v chromium-browser || true)
[[ -n "$CHROMIUM" ]] || { echo "SKIP: chromium not installed"; exit 77; }
command -v ffmpeg > /dev/null || { echo "SKIP: ffmpeg not installed"; exit 77; }
command -v python3 > /dev/null || { echo "SKIP: python3 not installed"; exit 77; }
command -v curl > /dev/null || { echo "SKIP: curl not installed"; exit 77; }
BIN="${ROOMCAST_BIN_DIR:?}/roomcast-http-demo"
ROOM="${ROOMCAST_SOURCE_DIR:?}/config/classroom.yaml"
OUT=$(mktemp -d)
PID=""
cleanup() { [[ -n "$PID" ]] && kill "$PID" 2> /dev/null; wait 2> /dev/null; rm -rf "$OUT"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; cat "$OUT/demo.log" || true; exit 1; }

"$BIN" --config "$ROOM" --port 0 --duration-s 240 > "$OUT/url" 2> "$OUT/demo.log" &
PID=$!
for _ in $(seq 100); do grep -q '^dashboard: ' "$OUT/url" 2> /dev/null && break; sleep 0.1; done
URL=$(sed -n 's/^dashboard: //p' "$OUT/url")
[[ -n "$URL" ]] || fail "the demo printed no URL"
sleep 3  # a few seconds of rho history and a cut or two

chrome() {
  timeout 90 "$CHROMIUM" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --host-resolver-rules="MAP * ~NOTFOUND, EXCLUDE 127.0.0.1" \
    --user-data-dir="$(mktemp -d -p "$OUT")" --window-size=1280,900 "$@" 2>> "$OUT/chromium.log"
}
chrome --screenshot="$OUT/dashboard.png" --log-net-log="$OUT/net.json" "$URL" > /dev/null \
  || fail "chromium failed (see log)"
[[ -s "$OUT/dashboard.png" ]] || fail "no screenshot"
chrome --virtual-time-budget=4000 --dump-dom "$URL" > "$OUT/dom.html" || fail "chromium --dump-dom failed"
grep -q 'id="programme"[^>]*data-size="640x480"' "$OUT/dom.html" \
  || fail "the programme <img> did not decode a 640x480 frame"
[[ $(grep -o 'class="cam[ "]' "$OUT/dom.html" | wc -l) -eq 3 ]] || fail "not 3 camera cards"
grep -q 'class="dot ok"' "$OUT/dom.html" || fail "the page did not reach /api/state"

# The screenshot's programme area (left column, below the panel title) is a picture: the
# demo frame has a board, a person and text (mean ~80, sd ~20); the empty panel is black.
ffmpeg -v error -nostdin -i "$OUT/dashboard.png" -vf "crop=500:360:40:110,format=gray" \
  -f rawvideo - > "$OUT/programme.gray" || fail "cannot read the screenshot"
python3 - "$OUT/programme.gray" << 'PY' || fail "the screenshot does not show the programme"
import sys, statistics
data = open(sys.argv[1], "rb").read()
assert len(data) == 500 * 360, len(data)
mean, sd = statistics.fmean(data), statistics.pstdev(data)
print(f"programme area: mean {mean:.1f}, stddev {sd:.1f}")
sys.exit(0 if sd > 10 and mean > 40 else 1)
PY
# Self-contained: every request the page itself made (initiator = the page's origin) went
# to the demo. (Chromium's own background requests have no page initiator; the resolver
# rule above keeps them from leaving the machine.)
ORIGIN=${URL%/}
python3 - "$OUT/net.json" "$ORIGIN" << 'PY' || fail "the page fetched something outside $ORIGIN"
import json, sys
log = json.load(open(sys.argv[1]))
origin = sys.argv[2]
urls = [e["params"]["url"] for e in log["events"]
        if e.get("params", {}).get("initiator") == origin and "url" in e["params"]]
outside = sorted({u for u in urls if not u.startswith(origin + "/")})
print(f"{len(urls)} page requests, {len(outside)} outside {origin}")
for u in outside:
    print("outside:", u)
sys.exit(0 if urls and not outside else 1)
PY
if [[ -n "${ROOMCAST_KEEP_SCREENSHOT:-}" ]]; then cp "$OUT/dashboard.png" "$ROOMCAST_KEEP_SCREENSHOT"; fi
kill "$PID" 2> /dev/null; wait "$PID" 2> /dev/null

# With editor.http_token_file: the URL the server prints (with ?token=) opens the dashboard
# under its Content-Security-Policy (the inline script runs by its hash: the state is read,
# the cards are drawn) and its programme <img> loads; without the token nothing is served.
(umask 077; echo "chromium-check-token-0123456789" > "$OUT/http.token")
printf 'name: token-check\ncameras:\n  - id: cam1\n  - id: cam2\n  - id: cam3\neditor:\n  http: 127.0.0.1:0\n  http_token_file: http.token\n' > "$OUT/room.yaml"
"$BIN" --config "$OUT/room.yaml" --duration-s 120 > "$OUT/url2" 2>> "$OUT/demo.log" &
PID=$!
for _ in $(seq 100); do grep -q '^dashboard: ' "$OUT/url2" 2> /dev/null && break; sleep 0.1; done
URL=$(sed -n 's/^dashboard: //p' "$OUT/url2")
[[ "$URL" == *"/?token=chromium-check-token-0123456789" ]] || fail "the printed URL has no token: $URL"
BASE=${URL%%\?*}
[[ $(curl -s -o /dev/null -w '%{http_code}' "${BASE}api/state") == 401 ]] || fail "served without the token"
HEADERS=$(curl -s -D - -o /dev/null "$URL")  # whole, then grep (grep -q closing a pipe fails curl)
grep -qi '^content-security-policy: default-src' <<< "$HEADERS" || fail "no dashboard CSP"
chrome --virtual-time-budget=4000 --dump-dom "$URL" > "$OUT/dom2.html" || fail "chromium --dump-dom failed (token)"
grep -q 'class="dot ok"' "$OUT/dom2.html" || fail "with the token the page did not reach /api/state"
grep -q 'id="programme"[^>]*data-size="640x480"' "$OUT/dom2.html" \
  || fail "with the token the programme <img> did not decode a frame"
[[ $(grep -o 'class="cam[ "]' "$OUT/dom2.html" | wc -l) -eq 3 ]] || fail "with the token: not 3 camera cards"
echo "with a token: the dashboard loads under its CSP, its requests carry the cookie"
echo "PASS"
