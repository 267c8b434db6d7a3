#!/usr/bin/env bash
# roomcast-scene end to end: a short render of config/classroom.yaml writes one MJPEG AVI and
# one calibration file per camera and one ground-truth line per frame; the same seed gives
# the same ground truth; misuse and a bad room file exit 2 with a one-line message.
set -euo pipefail
BIN="${ROOMCAST_BIN_DIR:?}/roomcast-scene"
CONFIG="${ROOMCAST_SOURCE_DIR:?}/config/classroom.yaml"
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$BIN" --help | grep -c -- '--frames' > /dev/null || fail "--help does not list --frames"

"$BIN" --config "$CONFIG" --seed 4 --frames 12 --out "$OUT/a" --log-level warn
for c in cam1 cam2 cam3; do
  [[ "$(head -c 4 "$OUT/a/$c.avi")" == RIFF ]] || fail "$c.avi is not an AVI file"
  [[ "$(head -c 12 "$OUT/a/$c.avi" | tail -c 4)" == "AVI " ]] || fail "$c.avi has no AVI header"
  grep -q 'MJPG' <(head -c 4096 "$OUT/a/$c.avi" | tr -c '[:print:]' ' ') || fail "$c.avi is not MJPEG"
  [[ $(stat -c %s "$OUT/a/$c.avi") -gt 50000 ]] || fail "$c.avi is too small for 12 frames"
  grep -q '^camera_matrix: !!opencv-matrix' "$OUT/a/$c.yml" || fail "$c.yml is not an OpenCV camera file"
done
[[ $(wc -l < "$OUT/a/groundtruth.jsonl") -eq 12 ]] || fail "groundtruth.jsonl should have 12 lines"
head -1 "$OUT/a/groundtruth.jsonl" | grep -q '"most_frontal_camera":"cam1"' || fail "frame 0 should face cam1"
tail -1 "$OUT/a/groundtruth.jsonl" | grep -q '"frame":11' || fail "last line should be frame 11"

# The written calibration files drive the scene just as the poses do.
sed -e "s#pose: {position_m: \[4.0, 5.8, 2.2\].*#calibration: $OUT/a/cam1.yml#" "$CONFIG" > "$OUT/calibrated.yaml"
grep -q "calibration: $OUT/a/cam1.yml" "$OUT/calibrated.yaml" || fail "could not rewrite cam1's pose"
"$BIN" --config "$OUT/calibrated.yaml" --seed 4 --frames 12 --out "$OUT/b" --log-level warn
cmp -s "$OUT/a/groundtruth.jsonl" "$OUT/b/groundtruth.jsonl" || fail "calibration file and pose disagree"

# Misuse: exit 2 and one line.
set +e
"$BIN" --frames 3 > "$OUT/err.txt" 2>&1; rc=$?
[[ $rc -eq 2 ]] || fail "missing --config exited $rc, not 2"
printf 'name: x\ncameras:\n  - id: cam1\n    pose: {position_m: [1, 1, 1], look_at_m: [2, 2, 1]}\nscene:\n  noise_sigma: loud\n' > "$OUT/bad.yaml"
"$BIN" --config "$OUT/bad.yaml" --out "$OUT/c" > "$OUT/err.txt" 2>&1; rc=$?
set -e
[[ $rc -eq 2 ]] || fail "bad room file exited $rc, not 2"
grep -q 'bad.yaml:6' "$OUT/err.txt" || fail "the error does not name file:line: $(cat "$OUT/err.txt")"
grep -q 'noise_sigma' "$OUT/err.txt" || fail "the error does not name the key"
echo "PASS"
