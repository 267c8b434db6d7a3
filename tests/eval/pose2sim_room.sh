#!/usr/bin/env bash
# Writes a roomcast room file for one of Pose2Sim's demo captures (four calibrated portrait
# cameras, https://github.com/perfanalytics/pose2sim, Pose2Sim/Demo_SinglePerson or
# Demo_MultiPerson), so that anyone with the data reproduces `roomcast-eval room` on it:
#
#   tests/eval/pose2sim_room.sh DATA_DIR OUT_DIR [--toml CALIB.toml] [--enrol CAM FRAME X,Y,HX,HY]
#
# DATA_DIR holds videos/cam01.mp4 .. cam04.mp4 and calibration/Calib_scene.toml (the
# multi-person demo has no TOML of its own: its Calib.qca.txt is the single-person demo's, so
# give that folder's TOML with --toml). The calibration is imported with roomcast-calibrate
# import into OUT_DIR/calib/camNN.yml and OUT_DIR/room.yaml names them. --enrol writes the
# target's front model from that head ellipse (roomcast-enroll --frame --ellipse) to
# OUT_DIR/person.yml and names it in tracker.models; without it, give roomcast-eval room
# --enrol CAM@FRAME with labels. The videos of cam01/cam02 are 1080 wide against 1088 in the
# calibration: the editor and the eval take that as a centred crop (common/camera.hpp).
# Programs are taken from ROOMCAST_BIN_DIR (default build/dev/bin). Nothing from DATA_DIR is
# copied; the room file points at it.
set -euo pipefail
usage() { sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
[[ $# -ge 2 ]] || usage
DATA=$(cd "$1" && pwd)
OUT=$2
shift 2
TOML="$DATA/calibration/Calib_scene.toml"
ENROL=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --toml) TOML=$2; shift 2 ;;
    --enrol) ENROL=("$2" "$3" "$4"); shift 4 ;;
    -h|--help) usage ;;
    *) echo "pose2sim_room.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
SRC=$(cd "$(dirname "$0")/../.." && pwd)
BIN=${ROOMCAST_BIN_DIR:-$SRC/build/dev/bin}
for c in cam01 cam02 cam03 cam04; do
  [[ -f "$DATA/videos/$c.mp4" ]] || { echo "pose2sim_room.sh: $DATA/videos/$c.mp4 is missing" >&2; exit 2; }
done
[[ -f "$TOML" ]] || { echo "pose2sim_room.sh: no calibration $TOML (give --toml)" >&2; exit 2; }
mkdir -p "$OUT/calib"
OUT=$(cd "$OUT" && pwd)
"$BIN/roomcast-calibrate" --log-level warn import --toml "$TOML" --out-dir "$OUT/calib" > /dev/null

MODELS=""
if [[ ${#ENROL[@]} -eq 3 ]]; then
  # The histogram layout is the default tracker section's (the room below has no tracker keys).
  "$BIN/roomcast-enroll" --log-level warn --video "$DATA/videos/${ENROL[0]}.mp4" \
    --frame "${ENROL[1]}" --ellipse "${ENROL[2]}" --view front -o "$OUT/person.yml"
  MODELS="  models: person.yml              # front model: ${ENROL[0]} frame ${ENROL[1]}, ellipse ${ENROL[2]}"
fi

{
  cat <<EOF
# Pose2Sim capture $(basename "$DATA"): four fixed portrait cameras (1080/1088 x 1920, 60 fps)
# in the corners of a biomechanics lab, calibration imported from $(basename "$TOML") with
# roomcast-calibrate import. Written by tests/eval/pose2sim_room.sh; the videos stay in
# $DATA/videos. Run:
#   roomcast-eval room --config $OUT/room.yaml \\
#     --videos cam01=$DATA/videos/cam01.mp4 cam02=... [--labels FILE --enrol cam01@0]
name: pose2sim-$(basename "$DATA")
editor:
  listen: 127.0.0.1:7700
  http: 127.0.0.1:8080
cameras:
EOF
  for c in cam01 cam02 cam03 cam04; do
    echo "  - id: $c"
    echo "    calibration: calib/$c.yml"
    echo "    source: file:$DATA/videos/$c.mp4"
  done
  cat <<EOF
director:
  wide_camera: cam01            # nobody tracks: cam01 (all four see the whole treadmill)
EOF
  if [[ -n "$MODELS" ]]; then
    echo "tracker:"
    echo "$MODELS"
  fi
} > "$OUT/room.yaml"
echo "$OUT/room.yaml"
