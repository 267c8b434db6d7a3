#!/usr/bin/env bash
# roomcast-worker on a real V4L2 camera: --list-devices, then 30 frames captured while the
# (absent) editor is retried. Skipped (77) on machines without /dev/video*.
set -euo pipefail
BIN=${ROOMCAST_BIN_DIR:?}
shopt -s nullglob
nodes=(/dev/video*)
if [ ${#nodes[@]} -eq 0 ]; then echo "skip: no /dev/video* on this machine"; exit 77; fi
"$BIN/roomcast-worker" --list-devices
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
for node in "${nodes[@]}"; do
  # The first node that opens as a capture device; metadata nodes exit 2.
  if "$BIN/roomcast-worker" --source "v4l2:$node" --editor 127.0.0.1:9 --max-frames 30 --duration-s 20 \
       --stats-file "$T/stats.json" --log-level warn; then
    grep -q '"frames_captured": 30' "$T/stats.json" || { echo "FAIL: $node did not deliver 30 frames"; cat "$T/stats.json"; exit 1; }
    echo "PASS: $node"
    exit 0
  fi
done
echo "skip: no node of ${nodes[*]} opens as a video capture device"
exit 77
