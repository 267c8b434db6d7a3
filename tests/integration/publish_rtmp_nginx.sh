#!/usr/bin/env bash
# The H.264 programme published to a streaming server, as deploy/README.md sets one up: nginx
# with the RTMP module (Debian's nginx + libnginx-mod-rtmp) on loopback, with a configuration
# this test writes (it also records what it receives, so the frames can be counted). The demo's
# editor (one synthetic worker) publishes to it with output.publish; beside it a second URL
# whose port refuses. Checks, reading the stream back from nginx with ffprobe:
#   - H.264 (constrained baseline/main) at the programme's size;
#   - as many frames in nginx's recording as the editor's own counter says it sent (3 %);
#   - nginx killed: the editor says so (failures counted, state "waiting"), nginx started
#     again: the editor reconnects by itself and the stream plays again;
#   - the refusing URL: failures counted, a clear message, the other publisher and the MJPEG
#     /stream.mjpg unaffected;
#   - the stream key is in no log line and not in /api/state or /metrics.
# Skips (77) without nginx, its RTMP module, ffprobe or curl.
set -uo pipefail
. "$(dirname "$0")/lib.sh"
require_programs roomcast-editor roomcast-worker
require_tools nginx ffprobe curl python3
MODULE=/usr/lib/nginx/modules/ngx_rtmp_module.so
[ -f $MODULE ] || { echo "SKIP: $MODULE missing (apt-get install libnginx-mod-rtmp)"; exit 77; }

RTMP_PORT=$((P1 + 2))
REFUSED_PORT=$((P1 + 3))
KEY=k3y-$RANDOM$RANDOM
mkdir -p "$TMP/nginx/rec" "$TMP/nginx/logs"
cat >"$TMP/nginx/nginx.conf" <<CONF
load_module $MODULE;
daemon off;
master_process off;
pid $TMP/nginx/nginx.pid;
error_log $TMP/nginx/logs/error.log info;
events { worker_connections 64; }
rtmp {
  server {
    listen 127.0.0.1:$RTMP_PORT;
    chunk_size 4096;
    application live {
      live on;
      record all;
      record_path $TMP/nginx/rec;
      record_unique on;
    }
  }
}
CONF
start_nginx() {
  nginx -p "$TMP/nginx" -e "$TMP/nginx/logs/error.log" -c "$TMP/nginx/nginx.conf" >>"$TMP/nginx.log" 2>&1 &
  NGINX_PID=$!
  pids+=($NGINX_PID)
  for _ in $(seq 1 50); do
    (exec 3<>/dev/tcp/127.0.0.1/$RTMP_PORT) 2>/dev/null && return 0
    sleep 0.1
  done
  fail "nginx does not listen on $RTMP_PORT"
}
start_nginx

make_room -e "s|^    bitrate_kbps: 1000 .*|    bitrate_kbps: 800|" -e "s|^  publish_retry_max_s: 30 .*|  publish_retry_max_s: 2|" \
  -e "s|^  publish: \[\]|  publish: [rtmp://127.0.0.1:$RTMP_PORT/live/$KEY, rtmp://127.0.0.1:$REFUSED_PORT/live/$KEY]|"
grep -q "publish: \[rtmp" "$TMP/room.yaml" && grep -q "^  publish_retry_max_s: 2$" "$TMP/room.yaml" ||
  fail "could not set output.publish in the room"
start_editor
"$BIN/roomcast-worker" --editor 127.0.0.1:$P1 --camera cam1 \
  --source "synthetic:$TMP/room.yaml?camera=cam1&seed=3" </dev/null >"$TMP/worker.log" 2>&1 &
pids+=($!)

state() { curl -sf --max-time 5 "http://127.0.0.1:$P2/api/state"; }
# pub I EXPR: the Python expression EXPR of /api/state's h264.publish[I] (bound to p).
pub() { state | python3 -c "import json,sys; p=json.load(sys.stdin)['h264']['publish'][$1]; print($2)"; }
wait_pub() {  # I EXPR VALUE SECONDS
  local v
  for _ in $(seq 1 $(($4 * 5))); do
    v=$(pub "$1" "$2" 2>/dev/null) && [ "$v" = "$3" ] && return 0
    sleep 0.2
  done
  fail "publisher $1: $2 is '$v', not '$3' after $4 s: $(state | python3 -c "import json,sys; print(json.load(sys.stdin).get('h264'))")"
}
wait_pub 0 "p['state']" publishing 30
echo "publishing: $(pub 0 "p['url']")"

# Read the live stream back from nginx.
probe=$(timeout 20 ffprobe -v error -analyzeduration 1000000 -select_streams v:0 \
  -show_entries stream=codec_name,profile,width,height -of csv=p=0 "rtmp://127.0.0.1:$RTMP_PORT/live/$KEY") ||
  fail "ffprobe cannot read the stream from nginx"
echo "ffprobe: $probe"
case "$probe" in
  h264,Main,640,480 | "h264,Constrained Baseline,640,480") ;;
  *) fail "the published stream is not 640x480 H.264 main/constrained baseline: $probe" ;;
esac

sleep 1
# The refusing URL: counted, a clear message, nothing else touched.
[ "$(pub 1 "p['state'] in ('waiting','connecting')")" = True ] || fail "the refusing URL is $(pub 1 "p['state']")"
[ "$(pub 1 "p['failures'] >= 1")" = True ] || fail "the refusing URL's failures are not counted"
grep -q "Publishing the programme to rtmp://127.0.0.1:$REFUSED_PORT/live/\*\*\* failed: Connection refused" "$TMP/editor.log" ||
  fail "no clear log line for the refusing URL"
timeout 20 ffprobe -v error -count_frames -read_intervals '%+#15' -show_entries stream=nb_read_frames \
  -of csv=p=0 "http://127.0.0.1:$P2/stream.mjpg" >"$TMP/mjpeg.txt" 2>&1 || fail "/stream.mjpg does not play"
echo "/stream.mjpg: $(cat "$TMP/mjpeg.txt") frames read"

# The server dies mid-stream and comes back.
kill -9 $NGINX_PID
wait $NGINX_PID 2>/dev/null
wait_pub 0 "p['failures'] >= 1 and p['state'] != 'publishing'" True 20
echo "nginx killed: $(pub 0 "p['state'] + ', ' + p['last_error']")"
grep -q "Publishing the programme to rtmp://127.0.0.1:$RTMP_PORT/live/\*\*\* stopped:" "$TMP/editor.log" ||
  fail "no log line for the lost server"
start_nginx
wait_pub 0 "p['state'] == 'publishing' and p['connects'] == 2" True 40
timeout 20 ffprobe -v error -analyzeduration 1000000 -select_streams v:0 -show_entries stream=codec_name,width -of csv=p=0 \
  "rtmp://127.0.0.1:$RTMP_PORT/live/$KEY" | grep -q '^h264,640' || fail "the stream does not play after nginx restarted"
echo "reconnected: $(pub 0 "'connects %d, failures %d, bytes %d' % (p['connects'], p['failures'], p['bytes'])")"

# /metrics, and the key nowhere.
curl -sf "http://127.0.0.1:$P2/metrics" >"$TMP/metrics.txt" || fail "no /metrics"
grep -q "^roomcast_publish_up{url=\"rtmp://127.0.0.1:$RTMP_PORT/live/\*\*\*\"} 1" "$TMP/metrics.txt" ||
  fail "/metrics: $(grep publish_up "$TMP/metrics.txt")"
grep -q '^roomcast_h264_frames_total{kind="encoded"} [1-9]' "$TMP/metrics.txt" || fail "/metrics counts no H.264 frames"
state >"$TMP/state.json"
# Read whole first: grep -q stops at the first match, and under pipefail curl's broken pipe
# would fail the line once the page is larger than a pipe's buffer.
curl -sf "http://127.0.0.1:$P2/" -o "$TMP/dashboard.html" || fail "no dashboard"
grep -q 'id="h264bar"' "$TMP/dashboard.html" || fail "the dashboard has no line for the publishers"
for f in "$TMP/editor.log" "$TMP/state.json" "$TMP/metrics.txt"; do
  grep -q "$KEY" "$f" && fail "the stream key is in $(basename "$f")"
done
# Frames nginx recorded on the second connection against the editor's own count of packets
# sent on it (logged when the editor stops and closes it).
sleep 2
stop_editor
sent=$(sed -n 's|.*Publishing the programme to rtmp://127.0.0.1:'$RTMP_PORT'/live/\*\*\* ended (the editor stops): \([0-9]*\) packets.*|\1|p' "$TMP/editor.log")
[ -n "$sent" ] || fail "no log line of what the editor sent"
rec=$(ls -t "$TMP"/nginx/rec/*.flv | head -1)
got=$(ffprobe -v error -count_packets -select_streams v:0 -show_entries stream=nb_read_packets -of csv=p=0 "$rec")
echo "the editor sent $sent packets on the second connection, nginx recorded $got"
python3 -c "import sys; s,g=$sent,${got:-0}; sys.exit(0 if s>60 and abs(s-g)<=max(3,0.03*s) else 1)" ||
  fail "nginx recorded $got frames, the editor says it sent $sent"
echo "PASS"
