#!/usr/bin/env bash
# roomcast-calibrate import on an Anipose-style TOML (tables [cam_N] with a name, trailing
# commas) written here with known geometry: the pose is read as world-to-camera
# (x_cam = R X + t, R from the Rodrigues vector) and the lens model as OpenCV's, so known
# world points land on pixels computed by hand below.
set -euo pipefail
BIN="${ROOMCAST_BIN_DIR:?}/roomcast-calibrate"
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cat > "$OUT/calibration.toml" <<'TOML'
[cam_0]
name = "A"
size = [ 1920, 1080,]
matrix = [ [ 1000.0, 0.0, 960.0,], [ 0.0, 1000.0, 540.0,], [ 0.0, 0.0, 1.0,],]
distortions = [ -0.1, 0.01, 0.0, 0.0, 0.0,]
rotation = [ 0.0, 0.0, 0.0,]
translation = [ 0.1, 0.2, 3.0,]

[cam_1]
name = "B"
size = [ 1280, 720,]
matrix = [ [ 800.0, 0.0, 640.0,], [ 0.0, 800.0, 360.0,], [ 0.0, 0.0, 1.0,],]
distortions = [ 0.0, 0.0, 0.0, 0.0, 0.0,]
rotation = [ 0.0, 0.0, 1.5707963267948966,]
translation = [ 0.0, 0.0, 3.0,]

[metadata]
adjusted = false
error = 0.0
TOML
"$BIN" --log-level warn import --toml "$OUT/calibration.toml" --out-dir "$OUT/cams" > /dev/null
[[ -f "$OUT/cams/A.yml" && -f "$OUT/cams/B.yml" ]] || fail "expected A.yml and B.yml"
grep -q '^image_width: 1280' "$OUT/cams/B.yml" || fail "B.yml lost the image size"

check() {  # camera point expected_u expected_v
  local got u v
  got=$("$BIN" --log-level warn project --camera "$OUT/cams/$1.yml" --point "$2")
  read -r _ _ _ u v <<< "$got"
  awk -v a="$u" -v b="$v" -v c="$3" -v d="$4" 'BEGIN { exit !((a-c)^2 + (b-d)^2 < 1e-4) }' ||
    fail "camera $1, point $2: got $u $v, expected $3 $4"
  echo "camera $1, point ($2): $u $v (expected $3 $4)"
}
# A: X = (-0.1, -0.2, 0) is on the optical axis 3 m ahead -> the principal point.
check A -0.1,-0.2,0 960 540
# A: X = (0.9, -0.2, 0) -> x_cam = (1, 0, 3), r^2 = 1/9, radial 1 - 0.1/9 + 0.01/81.
u=$(awk 'BEGIN { r2 = 1 / 9; printf "%.6f", 960 + 1000 / 3 * (1 - 0.1 * r2 + 0.01 * r2 * r2) }')
check A 0.9,-0.2,0 "$u" 540
# B: 90 degrees about z maps world x to camera y: X = (1, 0, 0) -> x_cam = (0, 1, 3), below
# the centre (camera y points down).
check B 1,0,0 640 "$(awk 'BEGIN { printf "%.6f", 360 + 800 / 3 }')"
echo "PASS"
