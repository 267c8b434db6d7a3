#!/usr/bin/env bash
# The roomcast-worker program against roomcast-eval's fake editor on 127.0.0.1: reports and
# thumbnails flow, full frames and head crops only while asked, nothing dropped on an idle machine is not
# asserted (the CI box is shared). Uses short runs; the figures come from
# `roomcast-eval worker` with its default 20 s.
set -euo pipefail
BIN=${ROOMCAST_BIN_DIR:?}
SRC=${ROOMCAST_SOURCE_DIR:?}
for tool in roomcast-worker roomcast-eval; do
  if [ ! -x "$BIN/$tool" ]; then echo "skip: $tool is not built"; exit 77; fi
done
cd "$SRC"
out=$("$BIN/roomcast-eval" worker --scene config/classroom.yaml --camera cam2 --seconds 4 --full-frames --head-crops --json)
echo "$out"
check() {  # check MODE FIELD OP VALUE
  local line got
  line=$(echo "$out" | grep -F "\"mode\":\"$1\"" || true)
  got=$(echo "$line" | grep -o "\"$2\":[-0-9.e+]*" | head -1 | cut -d: -f2)
  [ -n "$got" ] || { echo "FAIL: no $2 for $1"; exit 1; }
  if ! awk -v a="$got" -v b="$4" "BEGIN { exit !(a $3 b) }"; then echo "FAIL: $1 $2 = $got, expected $3 $4"; exit 1; fi
}
check editor exit_code == 0
check editor reports_received '>' 60
check editor thumbnails_received '>' 4
check editor full_frames_received == 0
check editor+full-frames full_frames_received '>' 30
check editor head_crops_received == 0
check editor+head-crops head_crops_received '>' 10
check editor+head-crops full_frames_received == 0
check no-editor exit_code == 0
check no-editor frames_processed '>' 60
echo "PASS"
