#!/usr/bin/env bash
# The motion engine's native and WebAssembly builds give the same vectors bit for bit
# (CTest motion.wasm_equal): a clip of 320 frames made from four opencv-doc photographs
# moved and turned by a known random walk, run in translation and in rotation mode through
# motion_replay (native) and motion_replay.js (the page's WASM module under node).
#   compare.sh MOTION_REPLAY MODULE.js WORK_DIR
# Exits 77 when opencv-doc's photographs or node are missing.
set -euo pipefail
replay=$1 module=$2 work=$3
data=/usr/share/doc/opencv-doc/examples/data
[[ -f $data/basketball1.png ]] || { echo "SKIP: opencv-doc is not installed"; exit 77; }
command -v node >/dev/null || { echo "SKIP: node is not installed"; exit 77; }
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work" && mkdir -p "$work"
"$replay" frames --out "$work/clip.grey"
for mode in translation rotation; do
  "$replay" run --frames "$work/clip.grey" --mode "$mode" >"$work/native_$mode.txt"
  node "$here/motion_replay.js" "$module" "$work/clip.grey" "$mode" >"$work/wasm_$mode.txt"
  valid=$(awk '$2 == "3ff0000000000000"' "$work/native_$mode.txt" | wc -l)
  # Column 5 is dtheta: rotation mode must have measured turns, or it compared nothing.
  turned=$(awk '$2 == "3ff0000000000000" && $5 != "0000000000000000"' "$work/native_$mode.txt" | wc -l)
  echo "$mode: $valid valid vectors, $turned with a turn"
  if ((valid < 300)); then
    echo "FAIL: $mode gave only $valid valid vectors (want >= 300)"
    exit 1
  fi
  if [[ $mode == rotation ]] && ((turned < 300)); then
    echo "FAIL: rotation mode measured a turn on only $turned frames"
    exit 1
  fi
  if ! cmp -s "$work/native_$mode.txt" "$work/wasm_$mode.txt"; then
    echo "FAIL: $mode: the WebAssembly build's vectors differ from the native build's:"
    diff "$work/native_$mode.txt" "$work/wasm_$mode.txt" | head -n 6
    echo "($(diff "$work/native_$mode.txt" "$work/wasm_$mode.txt" | grep -c '^<') frames differ)"
    exit 1
  fi
done
echo "native and WebAssembly vectors identical"
