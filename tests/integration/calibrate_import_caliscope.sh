#!/usr/bin/env bash
# roomcast-calibrate import on a caliscope camera_array.toml (tables [cameras.N] with cam_id,
# the rotation a 3x3 matrix, rotation_count, ignore) written here with known geometry: the
# pose is read as world-to-camera (x_cam = R X + t), cameras are named cam_<cam_id>, a camera
# with ignore = true is left out, rotation_count changes nothing, --world-offset-m moves the
# world, a world frame that is not floor-at-z=0 and z-up is warned about; and bad files are
# refused with exit 2 and a message naming the file, the line and the key.
set -euo pipefail
BIN="${ROOMCAST_BIN_DIR:?}/roomcast-calibrate"
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cat > "$OUT/camera_array.toml" <<'TOML'
[cameras.0]
cam_id = 0
rotation_count = 0
error = 0.5
ignore = false
size = [1280, 720]
matrix = [[800.0, 0.0, 640.0], [0.0, 800.0, 360.0], [0.0, 0.0, 1.0]]
distortions = [-0.1, 0.01, 0.0, 0.0, 0.0]
verified_resolutions = [[640, 480], [1280, 720]]
translation = [0.1, 0.2, 3.0]
rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]

[cameras.1]
cam_id = 1
rotation_count = -1
ignore = false
size = [1280, 720]
matrix = [[700.0, 0.0, 600.0], [0.0, 700.0, 350.0], [0.0, 0.0, 1.0]]
distortions = [0.0, 0.0, 0.0, 0.0, 0.0]
translation = [0.0, 0.0, 2.0]
rotation = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]

[cameras.2]
cam_id = 2
ignore = true
size = [1280, 720]
matrix = [[700.0, 0.0, 600.0], [0.0, 700.0, 350.0], [0.0, 0.0, 1.0]]
distortions = [0.0, 0.0, 0.0, 0.0, 0.0]
TOML
"$BIN" --log-level warn import --toml "$OUT/camera_array.toml" --out-dir "$OUT/cams" > "$OUT/list"
[[ -f "$OUT/cams/cam_0.yml" && -f "$OUT/cams/cam_1.yml" ]] || fail "expected cam_0.yml and cam_1.yml"
[[ ! -e "$OUT/cams/cam_2.yml" ]] || fail "cam_2 has ignore = true but was imported"
[[ $(wc -l < "$OUT/list") -eq 2 ]] || fail "expected two files listed, got: $(cat "$OUT/list")"
grep -q '^camera_id: cam_1' "$OUT/cams/cam_1.yml" || fail "cam_1.yml lost its id"

check() {  # camera point expected_u expected_v
  local got u v
  got=$("$BIN" --log-level warn project --camera "$OUT/cams/$1.yml" --point "$2")
  read -r _ _ _ u v <<< "$got"
  awk -v a="$u" -v b="$v" -v c="$3" -v d="$4" 'BEGIN { exit !((a-c)^2 + (b-d)^2 < 1e-4) }' ||
    fail "camera $1, point $2: got $u $v, expected $3 $4"
  echo "camera $1, point ($2): $u $v (expected $3 $4)"
}
# cam_0: X = (-0.1, -0.2, 0) is on the optical axis 3 m ahead -> the principal point.
check cam_0 -0.1,-0.2,0 640 360
# cam_0: X = (0.9, -0.2, 0) -> x_cam = (1, 0, 3), r^2 = 1/9, radial 1 - 0.1/9 + 0.01/81.
check cam_0 0.9,-0.2,0 "$(awk 'BEGIN { r2 = 1 / 9; printf "%.6f", 640 + 800 / 3 * (1 - 0.1 * r2 + 0.01 * r2 * r2) }')" 360
# cam_1: rows of R as written (not transposed): X = (1, 0, 0) -> x_cam = (0, 1, 2), below the
# principal point; rotation_count = -1 does not turn it.
check cam_1 1,0,0 600 "$(awk 'BEGIN { printf "%.6f", 350 + 700 / 2 }')"

# --world-offset-m moves the world frame (X' = X + d): the same pixels from points 1 m higher.
"$BIN" --log-level warn import --toml "$OUT/camera_array.toml" --out-dir "$OUT/up" \
  --world-offset-m 0,0,1 > /dev/null
mv "$OUT/cams" "$OUT/cams.orig" && mv "$OUT/up" "$OUT/cams"
check cam_0 -0.1,-0.2,1 640 360
check cam_1 1,0,1 600 "$(awk 'BEGIN { printf "%.6f", 350 + 700 / 2 }')"
# A camera below z = 0 (cam_0's centre is at z = -3) is warned about, naming the offset option;
# 5 m up, no camera is below the floor (the image-up warning stays: R = I looks sideways).
"$BIN" --log-level warn import --toml "$OUT/camera_array.toml" --out-dir "$OUT/w" 2> "$OUT/w.txt" > /dev/null
grep -q "camera cam_0 is 3.00 m below z = 0.*--world-offset-m" "$OUT/w.txt" ||
  fail "no warning about cam_0 below the floor: $(cat "$OUT/w.txt")"
grep -q "image-up direction is on average 90 degrees" "$OUT/w.txt" ||
  fail "no warning about z not being up: $(cat "$OUT/w.txt")"
"$BIN" --log-level warn import --toml "$OUT/camera_array.toml" --out-dir "$OUT/w" \
  --world-offset-m 0,0,5 2> "$OUT/w.txt" > /dev/null
! grep -q "below z = 0" "$OUT/w.txt" || fail "warned below the floor after the offset: $(cat "$OUT/w.txt")"
rc=0
msg=$("$BIN" --log-level warn import --toml "$OUT/camera_array.toml" --out-dir "$OUT/x" \
  --world-offset-m 0,0,inf 2>&1) || rc=$?
[[ $rc -eq 2 ]] || fail "an infinite --world-offset-m was accepted ($rc): $msg"

refused() {  # what the file should be refused for (grep -E on the message), then the TOML
  local why=$1 msg rc=0
  printf '%s\n' "$2" > "$OUT/bad.toml"
  msg=$("$BIN" --log-level warn import --toml "$OUT/bad.toml" --out-dir "$OUT/bad" 2>&1) || rc=$?
  [[ $rc -eq 2 ]] || fail "expected exit 2 for '$why', got $rc: $msg"
  grep -Eq -- "$why" <<< "$msg" || fail "message for '$why' was: $msg"
  echo "refused: $msg"
}
GOOD='cam_id = 0
size = [1280, 720]
matrix = [[800.0, 0.0, 640.0], [0.0, 800.0, 360.0], [0.0, 0.0, 1.0]]
distortions = [0.0, 0.0, 0.0, 0.0, 0.0]
translation = [0.0, 0.0, 2.0]'
# A scaled matrix is no rotation; the message names the line of the key (line 7).
refused 'bad.toml:7: \[cameras.0\]: .rotation. is not a rotation matrix' "[cameras.0]
$GOOD
rotation = [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]]"
# A reflection (det -1) neither.
refused 'bad.toml:7: \[cameras.0\]: .rotation. is not a rotation matrix' "[cameras.0]
$GOOD
rotation = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]"
# A camera with intrinsics but no extrinsic calibration yet.
refused 'bad.toml:1: \[cameras.0\]: camera cam_0 has no .rotation./.translation.' "[cameras.0]
cam_id = 0
size = [1280, 720]
matrix = [[800.0, 0.0, 640.0], [0.0, 800.0, 360.0], [0.0, 0.0, 1.0]]
distortions = [0.0, 0.0, 0.0, 0.0, 0.0]"
# A matrix of 2 rows.
refused 'bad.toml:4: \[cameras.0\]: .matrix. is not 3x3' "[cameras.0]
cam_id = 0
size = [1280, 720]
matrix = [[800.0, 0.0, 640.0], [0.0, 800.0, 360.0]]
distortions = [0.0, 0.0, 0.0, 0.0, 0.0]
translation = [0.0, 0.0, 2.0]
rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]"
# A number where an array belongs.
refused "bad.toml:6: \[cameras.0\]: key 'translation' is not an array" "[cameras.0]
cam_id = 0
size = [1280, 720]
matrix = [[800.0, 0.0, 640.0], [0.0, 800.0, 360.0], [0.0, 0.0, 1.0]]
distortions = [0.0, 0.0, 0.0, 0.0, 0.0]
translation = 2.0
rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]"
# Two tables with the same cam_id.
refused 'two cameras are named cam_0' "[cameras.0]
$GOOD
rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
[cameras.1]
$GOOD
rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]"
# Every camera ignored.
refused 'every camera under \[cameras\] has ignore = true' "[cameras.0]
ignore = true
$GOOD"
# TOML syntax error: the parser's line.
refused 'bad.toml:3: ' "[cameras.0]
cam_id = 0
size = [1280, 720"
echo "PASS"
