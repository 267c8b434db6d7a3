#!/usr/bin/env bash
# roomcast-worker on its own (issue 3's standalone mode): a synthetic clip rendered by
# roomcast-scene, models from roomcast-enroll, then
#   roomcast-worker --source file:clip.avi --model person.yml --no-editor --report-file out.jsonl
# must write one JSON object per frame, in order, with the documented fields, and track.
# Also: every kind of misuse is one line on stderr and exit 2.
set -euo pipefail
BIN=${ROOMCAST_BIN_DIR:?}
SRC=${ROOMCAST_SOURCE_DIR:?}
for tool in roomcast-worker roomcast-scene roomcast-enroll; do
  if [ ! -x "$BIN/$tool" ]; then echo "skip: $tool is not built"; exit 77; fi
done
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
W="$BIN/roomcast-worker"

expect_usage_error() {  # expect_usage_error "text in the message" args...
  local want=$1; shift
  set +e
  "$W" "$@" >/dev/null 2>"$T/err"
  local rc=$?
  set -e
  if [ $rc -ne 2 ]; then echo "FAIL: exit $rc (not 2) for: $*"; cat "$T/err"; exit 1; fi
  if ! grep -q -- "$want" "$T/err"; then echo "FAIL: no '$want' in the message for: $*"; cat "$T/err"; exit 1; fi
  if [ "$(grep -c 'roomcast-worker:' "$T/err")" -ne 1 ]; then echo "FAIL: not one line for: $*"; cat "$T/err"; exit 1; fi
}

expect_usage_error "unknown scheme 'rtsp'" --source rtsp://camera --editor 127.0.0.1:7700
expect_usage_error "no such file: $T/missing.avi" --source "file:$T/missing.avi" --editor 127.0.0.1:7700
expect_usage_error "no device: /dev/video97" --source v4l2:/dev/video97 --editor 127.0.0.1:7700
expect_usage_error "width=huge" --source "v4l2:/dev/video0?width=huge" --editor 127.0.0.1:7700
expect_usage_error "unknown parameter 'lopp'" --source "file:$T/x.avi?lopp=1" --editor 127.0.0.1:7700
expect_usage_error "camera 'cam9' is not in" --source "synthetic:$SRC/config/classroom.yaml?camera=cam9" --editor 127.0.0.1:7700
expect_usage_error "needs target models" --source "file:$T/x.avi" --no-editor
expect_usage_error "either --editor" --source "file:$T/x.avi"
expect_usage_error "expected x,y,hx,hy" --source "file:$T/x.avi" --no-editor --start-ellipse 10,20,0,5
expect_usage_error "expected x,y,hx,hy" --source "file:$T/x.avi" --no-editor --start-ellipse 10,20,5
expect_usage_error "start-ellipse needs target models" --source "file:$T/x.avi" --no-editor --start-ellipse 10,20,5,6
expect_usage_error "is not HOST:PORT" --source "synthetic:$SRC/config/classroom.yaml?camera=cam1" --editor nowhere
"$W" --help >/dev/null

FRAMES=90
"$BIN/roomcast-scene" --config "$SRC/config/classroom.yaml" --seed 5 --frames $FRAMES --out "$T/scene" --log-level warn
"$BIN/roomcast-enroll" --groundtruth "$T/scene/groundtruth.jsonl" --camera cam1 -o "$T/person.yml" --log-level warn
"$W" --source "file:$T/scene/cam1.avi" --model "$T/person.yml" --no-editor --report-file "$T/out.jsonl" \
  --stats-file "$T/stats.json" --log-level warn

lines=$(wc -l <"$T/out.jsonl")
if [ "$lines" -ne $FRAMES ]; then echo "FAIL: $lines report lines for $FRAMES frames"; exit 1; fi
# In order, from 0, with every documented field.
awk -v n=$FRAMES '
  { if ($0 !~ ("\"seq\":" (NR - 1) "[,}]")) { print "FAIL: line " NR " is not seq " NR - 1; bad = 1; exit 1 } }
  { for (i = 1; i <= 9; ++i) {
      split("\"seq\": \"status\": \"x\": \"y\": \"hx\": \"hy\": \"rho\":{ \"best_view\": \"update_ms\":", f, " ");
      if (index($0, f[i]) == 0) { print "FAIL: line " NR " lacks " f[i]; bad = 1; exit 1 } } }
  /"status":"tracking"/ { tracking++ }
  /"status":"(searching|tracking|lost)"/ { valid++ }
  END { if (bad) exit 1;
        if (valid != n) { print "FAIL: " n - valid " lines with an unknown status"; exit 1 }
        printf "standalone: %d frames, %d tracking\n", n, tracking;
        if (tracking < n / 2) { print "FAIL: tracking in fewer than half of the frames"; exit 1 } }' "$T/out.jsonl"
# --start-ellipse: the tracker starts around the head of the first frame (from the ground
# truth), so it is tracking from frame 0; a centre outside the frame is misuse.
start=$(python3 -c '
import json, sys
c = [c for c in json.loads(open(sys.argv[1]).readline())["cameras"] if c["id"] == "cam1"][0]
print("%.1f,%.1f,%.1f,%.1f" % (c["x_px"], c["y_px"], c["hx_px"], c["hy_px"]))' "$T/scene/groundtruth.jsonl")
expect_usage_error "outside the" --source "file:$T/scene/cam1.avi" --model "$T/person.yml" --no-editor \
  --start-ellipse 5000,10,10,12
"$W" --source "file:$T/scene/cam1.avi" --model "$T/person.yml" --no-editor --start-ellipse "$start" \
  --report-file "$T/start.jsonl" --log-level info 2>"$T/start.log" >/dev/null
grep -q "starts around" "$T/start.log" || { echo "FAIL: no start line in the log"; cat "$T/start.log"; exit 1; }
head -n 3 "$T/start.jsonl" | grep -c '"status":"tracking"' | grep -q '^3$' ||
  { echo "FAIL: not tracking on the first 3 frames with --start-ellipse $start"; head -n 3 "$T/start.jsonl"; exit 1; }
echo "start-ellipse $start: tracking from frame 0"
grep -q '"frames_dropped": 0' "$T/stats.json" || { echo "FAIL: a file read without realtime dropped frames"; cat "$T/stats.json"; exit 1; }
echo "PASS"
