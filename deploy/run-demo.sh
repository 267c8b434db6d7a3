#!/usr/bin/env bash
# The embedded demo: installs and builds roomcast, then renders the synthetic classroom
# (config/classroom.yaml) and runs the system on it. Prints where to look.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
roomcast_install_packages
roomcast_build
BIN="$ROOMCAST_BUILD_DIR/bin"
OUT="${ROOMCAST_DEMO_DIR:-$ROOMCAST_ROOT/build/demo}"
CONFIG="$ROOMCAST_ROOT/config/classroom.yaml"
mkdir -p "$OUT"
echo "roomcast demo: rendering the synthetic classroom into $OUT ..."
"$BIN/roomcast-scene" --config "$CONFIG" --seed 1 --frames 300 --out "$OUT"
echo
echo "roomcast demo: done. Look at:"
for f in "$OUT"/*.avi; do echo "  video        $f"; done
echo "  ground truth $OUT/groundtruth.jsonl"
echo "  calibration  $OUT/*.yml"
echo "Play a camera with: ffplay $OUT/cam1.avi"
