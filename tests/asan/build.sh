#!/usr/bin/env bash
# Builds every unit-test program under AddressSanitizer + UndefinedBehaviorSanitizer in its
# own tree, BUILD_DIR (default build/asan-unit): the `asan` preset's settings
# (ROOMCAST_SANITIZE=ON, no benchmarks), only the target roomcast_unit_tests. CTest runs it
# as asan.build before asan.unit (tests/asan/run.sh).
set -uo pipefail
SRC="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="${1:-$SRC/build/asan-unit}"
mkdir -p "$BUILD"
if [ ! -f "$BUILD/CMakeCache.txt" ]; then
  cmake --preset asan -S "$SRC" -B "$BUILD" >"$BUILD/configure.log" 2>&1 \
    || { tail -n 30 "$BUILD/configure.log"; echo "FAIL: configuring the ASan build"; exit 1; }
fi
start=$(date +%s)
nice cmake --build "$BUILD" -j "${ROOMCAST_JOBS:-$(nproc)}" --target roomcast_unit_tests \
  >"$BUILD/build.log" 2>&1 \
  || { grep -E -A5 "error|FAILED" "$BUILD/build.log" | head -n 40; echo "FAIL: building the unit tests under ASan+UBSan"; exit 1; }
echo "unit tests built under ASan+UBSan in $BUILD ($(( $(date +%s) - start )) s)"
