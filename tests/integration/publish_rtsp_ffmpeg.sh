#!/usr/bin/env bash
# The H.264 programme published over RTSP (TCP) to ffmpeg's own listener (`-rtsp_flags
# listen`) on loopback, which writes what it receives to an MPEG-TS file. The demo's editor
# (one synthetic worker) publishes to it; once it stops, the file must be 640x480 H.264 with as
# many frames as the editor logged it sent on that connection (within 3 %). Skips (77) without
# ffmpeg/ffprobe. (SRT to ffmpeg's SRT listener works by hand, but that listener ends with an
# I/O error in about half the runs here: not in CTest; docs/notes/output.md.)
set -uo pipefail
. "$(dirname "$0")/lib.sh"
require_programs roomcast-editor roomcast-worker
require_tools ffmpeg ffprobe curl python3

RTSP_PORT=$((P1 + 2))
ffmpeg -nostdin -v error -analyzeduration 1000000 -rtsp_flags listen -rtsp_transport tcp -i "rtsp://127.0.0.1:$RTSP_PORT/live" \
  -c copy -f mpegts "$TMP/rtsp.ts" >"$TMP/ffmpeg-rtsp.log" 2>&1 &
RTSP_PID=$!
pids+=($RTSP_PID)
sleep 1

make_room -e "s|^  publish: \[\]|  publish: ['rtsp://127.0.0.1:$RTSP_PORT/live']|"
grep -q "publish: \['rtsp" "$TMP/room.yaml" || fail "could not set output.publish in the room"
start_editor
"$BIN/roomcast-worker" --editor 127.0.0.1:$P1 --camera cam1 \
  --source "synthetic:$TMP/room.yaml?camera=cam1&seed=3" </dev/null >"$TMP/worker.log" 2>&1 &
pids+=($!)

publishing() {
  curl -sf --max-time 5 "http://127.0.0.1:$P2/api/state" |
    python3 -c "import json,sys; print(sum(p['state']=='publishing' and p['packets']>90 for p in json.load(sys.stdin)['h264']['publish']))"
}
for _ in $(seq 1 150); do
  [ "$(publishing 2>/dev/null)" = 1 ] && break
  sleep 0.2
done
[ "$(publishing)" = 1 ] || fail "not publishing to the listener"
sleep 4
stop_editor
sleep 1
kill -INT $RTSP_PID 2>/dev/null
wait $RTSP_PID 2>/dev/null

for kind in rtsp; do
  url="rtsp://127.0.0.1:$RTSP_PORT/live"
  sent=$(grep -F "Publishing the programme to $url ended (the editor stops): " "$TMP/editor.log" |
    sed -n 's/.*ended (the editor stops): \([0-9]*\) packets.*/\1/p')
  [ -n "$sent" ] || fail "no log line of what the editor sent to $url"
  probe=$(ffprobe -v error -count_packets -select_streams v:0 \
    -show_entries stream=codec_name,width,height,nb_read_packets -of csv=p=0 "$TMP/$kind.ts" | head -1) ||
    fail "ffprobe cannot read what the $kind listener received"
  echo "$kind: the editor sent $sent packets, the listener wrote $probe"
  case "$probe" in h264,640,480,*) ;; *) fail "$kind: not 640x480 H.264: $probe" ;; esac
  got=${probe##*,}
  python3 -c "import sys; s,g=$sent,$got; sys.exit(0 if s>60 and abs(s-g)<=max(3,0.03*s) else 1)" ||
    fail "$kind: the listener got $got frames, the editor says it sent $sent"
done
echo "PASS"
