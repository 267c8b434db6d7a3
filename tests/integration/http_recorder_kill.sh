#!/usr/bin/env bash
# Recording survives a crash: the demo records the programme in 1 s segments and is killed
# with SIGKILL mid-segment. Every closed segment (*.avi) must play in ffprobe/ffmpeg with
# about a second of frames, and at most the open segment (*.avi.part) is lost. Then a clean
# stop (SIGTERM) must close the open segment too. Skips (77) without ffprobe/ffmpeg.
set -euo pipefail
for tool in ffprobe ffmpeg; do
  command -v "$tool" > /dev/null || { echo "SKIP: $tool not installed"; exit 77; }
done
BIN="${ROOMCAST_BIN_DIR:?}/roomcast-http-demo"
ROOM="${ROOMCAST_SOURCE_DIR:?}/config/classroom.yaml"
OUT=$(mktemp -d)
PID=""
cleanup() { [[ -n "$PID" ]] && kill -9 "$PID" 2> /dev/null; wait 2> /dev/null; rm -rf "$OUT"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; cat "$OUT/demo.log" || true; ls -la "$OUT"/rec* || true; exit 1; }

check_segments() {  # dir min_count
  local n=0
  for seg in "$1"/*.avi; do
    [[ -e "$seg" ]] || continue
    frames=$(ffprobe -v error -count_frames -select_streams v:0 \
      -show_entries stream=codec_name,nb_read_frames -of csv=p=0 "$seg") || fail "ffprobe cannot read $seg"
    [[ "$frames" == mjpeg,* ]] || fail "$seg is not MJPEG ($frames)"
    count=${frames#mjpeg,}
    # 1 s segments at 30 fps; the last one of a clean stop may be short.
    (( count >= 1 && count <= 31 )) || fail "$seg has $count frames"
    errors=$(ffmpeg -v error -nostdin -i "$seg" -f null - 2>&1)
    [[ -z "$errors" ]] || fail "$seg does not decode cleanly: $errors"
    echo "$(basename "$seg"): $count frames"
    n=$((n + 1))
  done
  (( n >= $2 )) || fail "only $n closed segments in $1 (wanted >= $2)"
}

"$BIN" --config "$ROOM" --port 0 --record-dir "$OUT/rec" --segment-s 1 --log-level warn \
  > /dev/null 2> "$OUT/demo.log" &
PID=$!
sleep 4.5
kill -9 "$PID"
wait "$PID" 2> /dev/null || true
PID=""
parts=$(find "$OUT/rec" -name '*.part' | wc -l)
(( parts <= 1 )) || fail "$parts open segments left (at most 1 may be lost)"
check_segments "$OUT/rec" 3
echo "killed: $(find "$OUT/rec" -name '*.avi' | wc -l) closed segments play, $parts open segment lost"

"$BIN" --config "$ROOM" --port 0 --record-dir "$OUT/rec2" --segment-s 1 --log-level warn \
  > /dev/null 2> "$OUT/demo.log" &
PID=$!
sleep 2.5
kill -TERM "$PID"
wait "$PID" || fail "the demo did not stop cleanly on SIGTERM"
PID=""
[[ $(find "$OUT/rec2" -name '*.part' | wc -l) -eq 0 ]] || fail "a clean stop left an open segment"
check_segments "$OUT/rec2" 2
echo "PASS"
