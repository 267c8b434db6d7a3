#!/usr/bin/env bash
# roomcast-calibrate on Debian's opencv-doc chessboard pairs (left01..14 / right01..14, no
# 10): the figures must match what OpenCV reaches on them (about 0.44 px RMS and 0.13 px mean
# epipolar distance), the files it writes must load back with the same geometry, and misuse
# must exit 2. Skips (77) when opencv-doc's example data is not installed.
set -euo pipefail
DATA=/usr/share/doc/opencv-doc/examples/data
BIN="${ROOMCAST_BIN_DIR:?}/roomcast-calibrate"
[[ -f "$DATA/left01.jpg" && -f "$DATA/right01.jpg" ]] || { echo "SKIP: no opencv-doc data in $DATA"; exit 77; }
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
# below VALUE LIMIT: VALUE < LIMIT
below() { awk -v v="$1" -v l="$2" 'BEGIN { exit !(v + 0 < l + 0) }'; }
near() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= t) }'; }

# The quoted glob also matches left.jpg/right.jpg (612x459, another sample's pair): skipped.
"$BIN" --left "$DATA/left*.jpg" --right "$DATA/right*.jpg" --board 9x6 --square-m 0.025 \
  -o "$OUT/stereo.yml" --out-dir "$OUT/cams" --log-level warn > "$OUT/calib.txt"
cat "$OUT/calib.txt"
rms=$(sed -n 's/^RMS reprojection error: \([0-9.]*\) px.*/\1/p' "$OUT/calib.txt")
mean=$(sed -n 's/^epipolar distance.*: mean \([0-9.]*\) px, p95.*/\1/p' "$OUT/calib.txt")
p95=$(sed -n 's/^epipolar distance.*, p95 \([0-9.]*\) px,.*/\1/p' "$OUT/calib.txt")
pairs=$(sed -n 's/^pairs used: \([0-9]*\),.*/\1/p' "$OUT/calib.txt")
[[ -n "$rms" && -n "$mean" && -n "$p95" ]] || fail "figures missing from the output"
[[ "$pairs" == 13 ]] || fail "expected the 13 pairs with a board, used $pairs"
below "$rms" 0.47 || fail "RMS $rms px >= 0.47 px (OpenCV: about 0.44)"
below "$mean" 0.15 || fail "mean epipolar distance $mean px >= 0.15 px (OpenCV: about 0.13)"
below "$p95" 0.40 || fail "p95 epipolar distance $p95 px >= 0.40 px"
baseline=$(sed -n 's/^baseline: \([0-9.]*\) m/\1/p' "$OUT/calib.txt")
near "$baseline" 0.0835 0.002 || fail "baseline $baseline m, expected about 0.0835 m (25 mm squares)"

# The stereo file and the per-camera files load back and give the same epipolar figures.
for calib in "--stereo $OUT/stereo.yml" "--cameras $OUT/cams/left.yml $OUT/cams/right.yml"; do
  # shellcheck disable=SC2086
  again=$("$BIN" --log-level warn check $calib --left "$DATA/left*.jpg" --right "$DATA/right*.jpg" \
    --board 9x6 | sed -n 's/^epipolar distance.*: mean \([0-9.]*\) px, p95.*/\1/p')
  near "$again" "$mean" 0.0001 || fail "check $calib: mean $again px, calibration said $mean px"
done
grep -q '^M1: !!opencv-matrix' "$OUT/stereo.yml" || fail "stereo.yml has no M1"
grep -q '^camera_matrix: !!opencv-matrix' "$OUT/cams/left.yml" || fail "left.yml has no camera_matrix"

# The same measure on the files OpenCV's own stereo_calib sample wrote for these images
# (intrinsics.yml + extrinsics.yml): the sample prints 0.445 px, the two directions summed.
if [[ -f "$DATA/intrinsics.yml" && -f "$DATA/extrinsics.yml" ]]; then
  sample=$("$BIN" --log-level warn check --stereo "$DATA/intrinsics.yml" "$DATA/extrinsics.yml" \
    --left "$DATA/left*.jpg" --right "$DATA/right*.jpg" |
    sed -n 's/^epipolar error as OpenCV.*: \([0-9.]*\) px/\1/p')
  near "$sample" 0.445 0.005 || fail "OpenCV sample calibration measures $sample px, it prints 0.445"
  echo "OpenCV's own stereo_calib output measured here: $sample px (sample prints 0.445411)"
fi

# Misuse: one clear line, exit 2.
expect2() {
  local rc=0
  "$BIN" "$@" > "$OUT/misuse.txt" 2>&1 || rc=$?
  [[ $rc == 2 ]] || { cat "$OUT/misuse.txt"; fail "'$*' exited $rc, expected 2"; }
  [[ $(wc -l < "$OUT/misuse.txt") == 1 ]] || { cat "$OUT/misuse.txt"; fail "'$*': not one line"; }
}
expect2 --left "$OUT/none*.jpg" --right "$DATA/right*.jpg"
expect2 --left "$DATA/left*.jpg" --right "$DATA/right*.jpg" --board 9by6
expect2 --left "$DATA/left*.jpg"
expect2 check --stereo "$OUT/missing.yml" --left "$DATA/left*.jpg" --right "$DATA/right*.jpg"
expect2 check --stereo "$OUT/cams/left.yml" --left "$DATA/left*.jpg" --right "$DATA/right*.jpg"
expect2 --bogus
"$BIN" --help | grep -c -- '--square-m' > /dev/null || fail "--help does not list --square-m"
echo "PASS: RMS $rms px, epipolar mean $mean px, p95 $p95 px"
