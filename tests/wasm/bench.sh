#!/usr/bin/env bash
# Per-frame time of the motion engine at 320x240, its WebAssembly build under node (V8, as in
# Chromium) against the native build, on the same clip in the same run (a benchmark: it
# prints, it asserts nothing). The clip runs `repeat` times (5); the first run warms the
# JIT up and is not timed, p50/p99 are over every frame of the others.
#   bench.sh [BUILD_DIR] [translation|rotation] [repeat]
set -euo pipefail
build=${1:-build/dev} mode=${2:-rotation} repeat=${3:-5}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$build/bin/motion_replay" frames --out "$work/clip.grey" 2>/dev/null
native=$("$build/bin/motion_replay" run --frames "$work/clip.grey" --mode "$mode" --repeat "$repeat" 2>&1 >/dev/null)
wasm=$(node "$here/motion_replay.js" "$build/web/roomcast_motion.js" "$work/clip.grey" "$mode" "$repeat" 2>&1 >/dev/null)
echo "$native"
echo "$wasm"
n50=$(sed -n 's/.*p50_us=\([0-9.]*\).*/\1/p' <<<"$native") n99=$(sed -n 's/.*p99_us=\([0-9.]*\).*/\1/p' <<<"$native")
w50=$(sed -n 's/.*p50_us=\([0-9.]*\).*/\1/p' <<<"$wasm") w99=$(sed -n 's/.*p99_us=\([0-9.]*\).*/\1/p' <<<"$wasm")
awk -v a="$w50" -v b="$n50" -v c="$w99" -v d="$n99" \
  'BEGIN { printf "wasm/native: p50 %.2fx, p99 %.2fx\n", a / b, c / d }'
