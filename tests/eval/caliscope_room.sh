#!/usr/bin/env bash
# Writes a roomcast room file for a caliscope session (https://github.com/mprib/caliscope,
# tests/sessions/NAME: camera_array.toml and calibration/extrinsic/cam_0..3.mp4, four webcams
# around a desk, 1280x720 at 6 fps), and with --run also runs roomcast-eval room on it, so
# anyone with the data reproduces the figures in tests/eval/README.md:
#
#   tests/eval/caliscope_room.sh SESSION_DIR OUT_DIR [--videos DIR] [--world-offset-m DX,DY,DZ]
#                                [--enrol CAM FRAME X,Y,HX,HY] [--run [roomcast-eval room args...]]
#
# The calibration is imported with roomcast-calibrate import into OUT_DIR/calib/cam_N.yml,
# with the world moved by --world-offset-m (default 0,0,1.2: caliscope's origin is where the
# board lay, near the seated man's head in tests/sessions/charuco_calibration; 1.2 m puts a
# floor at z = 0 under it, so the consensus's head-height range means what it says).
# --videos: the folder of cam_N.mp4 if not SESSION_DIR/calibration/extrinsic. --enrol writes
# the target's front model from that head ellipse (roomcast-enroll) to OUT_DIR/person.yml and
# names it in tracker.models; without it give roomcast-eval room --enrol CAM@FRAME with labels.
# --run: everything after it goes to roomcast-eval room (e.g. --labels FILE --enrol cam_2@0
# --json). Programs are taken from ROOMCAST_BIN_DIR (default build/dev/bin). Nothing from the
# session is copied; the room file points at it.
set -euo pipefail
usage() { sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
[[ $# -ge 2 ]] || usage
SESSION=$(cd "$1" && pwd)
OUT=$2
shift 2
VIDEOS_DIR="$SESSION/calibration/extrinsic"
OFFSET=0,0,1.2
ENROL=()
RUN=0
RUN_ARGS=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --videos) VIDEOS_DIR=$(cd "$2" && pwd); shift 2 ;;
    --world-offset-m) OFFSET=$2; shift 2 ;;
    --enrol) ENROL=("$2" "$3" "$4"); shift 4 ;;
    --run) RUN=1; shift; RUN_ARGS=("$@"); break ;;
    -h|--help) usage ;;
    *) echo "caliscope_room.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
SRC=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${ROOMCAST_BIN_DIR:-$SRC/build/dev/bin}
TOML="$SESSION/camera_array.toml"
[[ -f "$TOML" ]] || { echo "caliscope_room.sh: no calibration $TOML" >&2; exit 2; }
mkdir -p "$OUT/calib"
OUT=$(cd "$OUT" && pwd)
# One camera file per camera that is not ignored; their names (cam_N) are the videos' names.
mapfile -t CALIBS < <("$BIN/roomcast-calibrate" --log-level warn import --toml "$TOML" \
  --out-dir "$OUT/calib" --world-offset-m "$OFFSET")
CAMS=()
for f in "${CALIBS[@]}"; do
  c=$(basename "$f" .yml)
  [[ -f "$VIDEOS_DIR/$c.mp4" ]] || { echo "caliscope_room.sh: $VIDEOS_DIR/$c.mp4 is missing" >&2; exit 2; }
  CAMS+=("$c")
done

MODELS=""
if [[ ${#ENROL[@]} -eq 3 ]]; then
  "$BIN/roomcast-enroll" --log-level warn --video "$VIDEOS_DIR/${ENROL[0]}.mp4" \
    --frame "${ENROL[1]}" --ellipse "${ENROL[2]}" --view front -o "$OUT/person.yml"
  MODELS="  models: person.yml              # front model: ${ENROL[0]} frame ${ENROL[1]}, ellipse ${ENROL[2]}"
fi

{
  cat <<EOF2
# caliscope session $(basename "$SESSION"): ${#CAMS[@]} webcams around a desk (1280x720, 6 fps),
# calibration imported from camera_array.toml with roomcast-calibrate import
# --world-offset-m $OFFSET. Written by tests/eval/caliscope_room.sh; the videos stay in
# $VIDEOS_DIR. Run:
#   roomcast-eval room --config $OUT/room.yaml \\
#     --videos cam_0=$VIDEOS_DIR/cam_0.mp4 ... [--labels FILE --enrol cam_2@0]
name: caliscope-$(basename "$SESSION")
editor:
  listen: 127.0.0.1:7700
  http: 127.0.0.1:8080
cameras:
EOF2
  for c in "${CAMS[@]}"; do
    echo "  - id: $c"
    echo "    calibration: calib/$c.yml"
    echo "    source: file:$VIDEOS_DIR/$c.mp4"
  done
  cat <<EOF2
director:
  wide_camera: ${CAMS[0]}           # nobody tracks: ${CAMS[0]}
epipolar:
  # A seated man at a desk, the floor $(echo "$OFFSET" | cut -d, -f3) m below caliscope's origin:
  head_height_m: [0.8, 1.8]
  # Heads of the man triangulated from three views land 8-29 px from the fourth (the centre of
  # a close-up head ellipse is not one 3-D point from every side); the board's corners 1-3 px.
  calibration_error_px: 30
  floor_area_m: [-3, -3, 3, 3]  # a small office around the desk (caliscope's x, y)
EOF2
  if [[ -n "$MODELS" ]]; then
    echo "tracker:"
    echo "$MODELS"
  fi
} > "$OUT/room.yaml"
echo "$OUT/room.yaml"
if [[ $RUN -eq 1 ]]; then
  VIDEO_ARGS=()
  for c in "${CAMS[@]}"; do VIDEO_ARGS+=("$c=$VIDEOS_DIR/$c.mp4"); done
  "$BIN/roomcast-eval" room --config "$OUT/room.yaml" --videos "${VIDEO_ARGS[@]}" "${RUN_ARGS[@]}"
fi
