#!/usr/bin/env bash
# The HTTP output as a user would use it with ffmpeg's tools: ffprobe reads /stream.mjpg
# (both as a raw MJPEG stream and through ffmpeg's multipart demuxer, as ffplay/VLC/OBS do),
# a camera's own stream and the snapshot decode, and the protocol answers 404/405/HEAD.
# Runs roomcast-http-demo (generated frames) on a free loopback port. Skips (77) without
# ffprobe/ffmpeg/curl.
set -euo pipefail
for tool in ffprobe ffmpeg curl; do
  command -v "$tool" > /dev/null || { echo "SKIP: $tool not installed"; exit 77; }
done
BIN="${ROOMCAST_BIN_DIR:?}/roomcast-http-demo"
ROOM="${ROOMCAST_SOURCE_DIR:?}/config/classroom.yaml"
OUT=$(mktemp -d)
PID=""
cleanup() { [[ -n "$PID" ]] && kill "$PID" 2> /dev/null; wait 2> /dev/null; rm -rf "$OUT"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; cat "$OUT/demo.log" || true; exit 1; }

"$BIN" --config "$ROOM" --port 0 --duration-s 120 --log-level warn > "$OUT/url" 2> "$OUT/demo.log" &
PID=$!
for _ in $(seq 100); do grep -q '^dashboard: ' "$OUT/url" 2> /dev/null && break; sleep 0.1; done
URL=$(sed -n 's/^dashboard: //p' "$OUT/url")
[[ -n "$URL" ]] || fail "the demo printed no URL"
echo "demo at $URL"

# ffprobe on the raw MJPEG bytes of the stream.
timeout 30 ffprobe -v error -show_streams -f mjpeg "${URL}stream.mjpg" > "$OUT/probe.txt" \
  || fail "ffprobe could not read ${URL}stream.mjpg"
grep -q '^codec_name=mjpeg$' "$OUT/probe.txt" || fail "ffprobe: not an MJPEG stream"
grep -q '^width=640$' "$OUT/probe.txt" || fail "ffprobe: width is not 640"
grep -q '^height=480$' "$OUT/probe.txt" || fail "ffprobe: height is not 480"

# ffmpeg picks the multipart demuxer itself from the Content-Type (what ffplay does).
timeout 30 ffmpeg -v error -nostdin -i "${URL}stream.mjpg" -frames:v 10 -f framemd5 "$OUT/frames.md5" \
  || fail "ffmpeg could not decode 10 frames of the programme"
[[ $(grep -vc '^#' "$OUT/frames.md5") -eq 10 ]] || fail "ffmpeg decoded fewer than 10 frames"
# Frames differ (the stream moves): at least 5 distinct hashes of 10.
[[ $(grep -v '^#' "$OUT/frames.md5" | awk -F, '{print $6}' | sort -u | wc -l) -ge 5 ]] \
  || fail "the programme does not change between frames"

timeout 30 ffmpeg -v error -nostdin -i "${URL}cameras/cam2/stream.mjpg" -frames:v 3 -f null - \
  || fail "ffmpeg could not read a camera's own stream"

curl -sf -o "$OUT/snap.jpg" "${URL}snapshot.jpg" || fail "no snapshot"
ffprobe -v error -show_entries stream=width,height -of csv=p=0 "$OUT/snap.jpg" | grep -c '^640,480$' > /dev/null \
  || fail "the snapshot is not a 640x480 image"
curl -sf -o "$OUT/thumb.jpg" "${URL}cameras/cam1/thumbnail.jpg" || fail "no thumbnail"
ffprobe -v error -show_entries stream=width -of csv=p=0 "$OUT/thumb.jpg" | grep -c '^320$' > /dev/null \
  || fail "the thumbnail is not 320 wide (output.thumbnail_width_px)"

code() { curl -s -o /dev/null -w '%{http_code}' "$@"; }
[[ $(code "${URL}no/such/page") == 404 ]] || fail "unknown path is not 404"
[[ $(code "${URL}cameras/cam9/stream.mjpg") == 404 ]] || fail "unknown camera is not 404"
[[ $(code -X POST "${URL}api/state") == 405 ]] || fail "POST /api/state is not 405"
curl -sI "${URL}stream.mjpg" | grep -ci '^content-type: multipart/x-mixed-replace;boundary=roomcastframe' > /dev/null \
  || fail "HEAD /stream.mjpg has no multipart Content-Type"
curl -sf "${URL}api/state" | grep -c '"on_air"' > /dev/null || fail "/api/state has no on_air"
curl -sf "${URL}metrics" > "$OUT/metrics.txt" || fail "no /metrics"
grep -q '^roomcast_http_frames_sent_total{stream="programme"} [1-9]' "$OUT/metrics.txt" \
  || fail "/metrics does not count programme frames sent"
grep -q '^# TYPE roomcast_http_frame_latency_seconds histogram$' "$OUT/metrics.txt" \
  || fail "/metrics has no latency histogram"
echo "PASS"
