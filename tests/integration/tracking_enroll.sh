#!/usr/bin/env bash
# roomcast-enroll writes a model file the tracker reads, and refuses bad command lines.
set -euo pipefail
BIN="${ROOMCAST_BIN_DIR:?}"
IMG="${ROOMCAST_SHARED_DIR:-}/data/tracking/otb_girl/img/0001.jpg"
[ -f "$IMG" ] || { echo "skip: $IMG missing"; exit 77; }
[ -x "$BIN/roomcast-enroll" ] || { echo "skip: roomcast-enroll not built"; exit 77; }
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
# OTB Girl frame 1: box 57 21 31 45 (1-based) -> ellipse centre 71.5,42.5, half axes 15.5,22.5
"$BIN/roomcast-enroll" --video "$IMG" --frame 0 --ellipse 71.5,42.5,15.5,22.5 --view front \
  --frame 0 --ellipse 72,43,14,20 --view front --log-level warn -o "$TMP/girl.yml"
grep -q "format: roomcast-target-models" "$TMP/girl.yml"
[ "$(grep -c "view: front" "$TMP/girl.yml")" -eq 1 ]  # two entries of one view -> one model
set +e
"$BIN/roomcast-enroll" --video "$IMG" --frame 0 --ellipse 1,2,3 --view front -o "$TMP/x.yml" 2>/dev/null
[ $? -eq 2 ] || { echo "malformed --ellipse should exit 2"; exit 1; }
"$BIN/roomcast-enroll" --video "$IMG" --frame 0 --ellipse 500,500,10,10 --view front -o "$TMP/x.yml" 2>/dev/null
[ $? -eq 2 ] || { echo "ellipse outside the image should exit 2"; exit 1; }
"$BIN/roomcast-enroll" -o "$TMP/x.yml" 2>/dev/null
[ $? -eq 2 ] || { echo "no input should exit 2"; exit 1; }
echo ok
