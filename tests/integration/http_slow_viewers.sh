#!/usr/bin/env bash
# 50 concurrent slow viewers (curl reading 8 kB/s each, far below the programme's rate)
# keep the server's memory bounded: the demo's resident memory stays within 40 MB of what
# it was before they came and does not grow while they stay, the server skips frames for
# them instead of queueing, a fast viewer still gets the stream at full rate, and the
# viewer over output.max_viewers gets 503. Skips (77) without curl/ffmpeg.
set -euo pipefail
for tool in curl ffmpeg; do
  command -v "$tool" > /dev/null || { echo "SKIP: $tool not installed"; exit 77; }
done
BIN="${ROOMCAST_BIN_DIR:?}/roomcast-http-demo"
OUT=$(mktemp -d)
PID=""
CURLS=()
cleanup() {
  for p in "${CURLS[@]}"; do kill "$p" 2> /dev/null || true; done
  [[ -n "$PID" ]] && kill "$PID" 2> /dev/null
  wait 2> /dev/null
  rm -rf "$OUT"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; tail -20 "$OUT/demo.log" || true; exit 1; }
# The classroom with room for 50 slow viewers + 1 fast one exactly.
sed 's/^\(  max_viewers:\).*/\1 51/' "${ROOMCAST_SOURCE_DIR:?}/config/classroom.yaml" > "$OUT/room.yaml"
grep -q 'max_viewers: 51' "$OUT/room.yaml" || fail "could not set max_viewers"

"$BIN" --config "$OUT/room.yaml" --port 0 --duration-s 300 --log-level warn > "$OUT/url" 2> "$OUT/demo.log" &
PID=$!
for _ in $(seq 100); do grep -q '^dashboard: ' "$OUT/url" 2> /dev/null && break; sleep 0.1; done
URL=$(sed -n 's/^dashboard: //p' "$OUT/url")
[[ -n "$URL" ]] || fail "the demo printed no URL"
rss() { awk '/^VmRSS:/ {print int($2 / 1024)}' "/proc/$PID/status"; }
metric() { curl -sf "${URL}metrics" | awk -v m="$1" '$1 == m {s += $2} END {print s + 0}'; }

# Warm up with one viewer so the programme is being produced, then take the baseline.
timeout 30 ffmpeg -v error -nostdin -i "${URL}stream.mjpg" -frames:v 30 -f null - || fail "no stream"
RSS0=$(rss)
for i in $(seq 50); do
  curl -s --limit-rate 8k -o /dev/null "${URL}stream.mjpg" &
  CURLS+=($!)
done
for _ in $(seq 100); do [[ $(metric roomcast_viewers) -ge 50 ]] && break; sleep 0.1; done
[[ $(metric roomcast_viewers) -eq 50 ]] || fail "$(metric roomcast_viewers) viewers connected, not 50"
sleep 4
RSS1=$(rss)
# A fast viewer alongside the 50 slow ones gets 60 frames at about the programme rate.
START=$(date +%s.%N)
timeout 30 ffmpeg -v error -nostdin -i "${URL}stream.mjpg" -frames:v 60 -f null - &
FAST=$!
for _ in $(seq 100); do [[ $(metric roomcast_viewers) -ge 51 ]] && break; sleep 0.1; done
# That fast viewer is number 51 = max_viewers: one more gets 503.
CODE=$(curl -s -o /dev/null -w '%{http_code}' --max-time 5 "${URL}stream.mjpg" || true)
wait "$FAST" || fail "the fast viewer did not get 60 frames"
FAST_S=$(awk -v a="$START" -v b="$(date +%s.%N)" 'BEGIN {printf "%.2f", b - a}')
[[ "$CODE" == 503 ]] || fail "viewer 52 got $CODE, not 503"
sleep 4
RSS2=$(rss)
SKIPPED=$(metric 'roomcast_http_frames_skipped_total{stream="programme"}')
echo "RSS before viewers ${RSS0} MB, with 50 slow viewers ${RSS1} MB, 4 s later ${RSS2} MB;" \
     "frames skipped for slow viewers: $SKIPPED; fast viewer: 60 frames in ${FAST_S} s"
(( RSS1 - RSS0 <= 40 )) || fail "50 slow viewers cost $((RSS1 - RSS0)) MB"
(( RSS2 - RSS1 <= 8 )) || fail "memory grows while slow viewers stay (+$((RSS2 - RSS1)) MB in 4 s)"
(( SKIPPED > 1000 )) || fail "only $SKIPPED frames skipped: slow viewers are being queued for"
awk -v s="$FAST_S" 'BEGIN {exit !(s < 6)}' || fail "the fast viewer took ${FAST_S} s for 60 frames (2 s at 30 fps)"
echo "PASS"
