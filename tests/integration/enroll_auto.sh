#!/usr/bin/env bash
# roomcast-enroll --auto: a model file with a front model from Megamind.avi's face (Debian's
# opencv-doc), exit 1 with a message on a clip without a usable face (vtest.avi: people
# far away), exit 2 on misuse. Skips (77) when opencv-doc is not installed.
set -euo pipefail
BIN="${ROOMCAST_BIN_DIR:?}"
DATA=/usr/share/doc/opencv-doc/examples/data
[ -f "$DATA/Megamind.avi" ] || { echo "SKIP: $DATA/Megamind.avi missing (opencv-doc)"; exit 77; }
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
"$BIN/roomcast-enroll" --auto --video "$DATA/Megamind.avi" --max-frames 80 -o "$TMP/mm.yml" \
  2> "$TMP/log"
grep -q "format: roomcast-target-models" "$TMP/mm.yml" || { echo "FAIL: no model file"; exit 1; }
grep -q "view: front" "$TMP/mm.yml" || { echo "FAIL: no front model"; exit 1; }
grep -q "Enrolled view front from frame" "$TMP/log" || { echo "FAIL: enrolment not logged"; exit 1; }
set +e
"$BIN/roomcast-enroll" --auto --video "$DATA/vtest.avi" --max-frames 40 -o "$TMP/none.yml" \
  2> "$TMP/none.log"
rc=$?
[ $rc -eq 1 ] || { echo "FAIL: a clip without faces gave exit $rc, not 1"; exit 1; }
grep -q "no frontal face" "$TMP/none.log" || { echo "FAIL: no message"; cat "$TMP/none.log"; exit 1; }
[ ! -e "$TMP/none.yml" ] || { echo "FAIL: wrote a model without a face"; exit 1; }
"$BIN/roomcast-enroll" --auto -o "$TMP/x.yml" 2> /dev/null
[ $? -eq 2 ] || { echo "FAIL: --auto without --video should exit 2"; exit 1; }
"$BIN/roomcast-enroll" --auto --video "$DATA/Megamind.avi" --ellipse 1,2,3,4 --frame 0 \
  --view front -o "$TMP/x.yml" 2> /dev/null
[ $? -eq 2 ] || { echo "FAIL: --auto with --ellipse should exit 2"; exit 1; }
set -e
echo "PASS: $(grep -c 'view:' "$TMP/mm.yml") model(s) from Megamind.avi"
