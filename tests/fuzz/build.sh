#!/usr/bin/env bash
# The sanitizer build: the libFuzzer targets (tests/fuzz/fuzz_*.cpp) and every unit-test
# program (target roomcast_unit_tests, run by tests/asan/run.sh) in their own clang build,
# BUILD_DIR (default build/fuzz): the whole tree under -fsanitize=address,undefined, so a bug
# below a target (framing, protobuf handling, the editor core) is caught where it happens.
# ROOMCAST_FUZZ_UNIT=0 makes the fuzz targets only. Exits 77 (CTest: skipped) without clang++
# or libFuzzer (Debian: clang, libclang-rt-14-dev).
set -uo pipefail
SRC="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="${1:-$SRC/build/fuzz}"
CXX_BIN="${ROOMCAST_FUZZ_CXX:-clang++}"
C_BIN="${ROOMCAST_FUZZ_CC:-clang}"
command -v "$CXX_BIN" >/dev/null || { echo "SKIP: $CXX_BIN not installed (apt-get install clang)"; exit 77; }
mkdir -p "$BUILD"
echo 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }' \
  >"$BUILD/probe.cpp"
if ! "$CXX_BIN" -fsanitize=fuzzer,address,undefined "$BUILD/probe.cpp" -o "$BUILD/probe" 2>"$BUILD/probe.log"; then
  echo "SKIP: $CXX_BIN cannot link libFuzzer (apt-get install libclang-rt-14-dev):"
  head -n 3 "$BUILD/probe.log"
  exit 77
fi
GEN=()
command -v ninja >/dev/null && GEN=(-G Ninja)
FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fsanitize=fuzzer-no-link -fno-omit-frame-pointer"
if [ ! -f "$BUILD/CMakeCache.txt" ]; then
  cmake -S "$SRC" -B "$BUILD" "${GEN[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DROOMCAST_BUILD_BENCH=OFF \
    -DCMAKE_C_COMPILER="$C_BIN" -DCMAKE_CXX_COMPILER="$CXX_BIN" -DROOMCAST_FUZZ=ON \
    -DCMAKE_C_FLAGS="$FLAGS" -DCMAKE_CXX_FLAGS="$FLAGS" >"$BUILD/configure.log" 2>&1 \
    || { tail -n 30 "$BUILD/configure.log"; echo "FAIL: configuring the fuzz build"; exit 1; }
fi
TARGETS=(fuzz_frame_decoder fuzz_room_config fuzz_editor_core fuzz_http_request)
[ "${ROOMCAST_FUZZ_UNIT:-1}" = 0 ] || TARGETS+=(roomcast_unit_tests)
start=$(date +%s)
# The log to a file: a whole tree's compile lines would bury a failure in CTest's output.
nice cmake --build "$BUILD" -j "${ROOMCAST_JOBS:-2}" --target "${TARGETS[@]}" >"$BUILD/build.log" 2>&1 \
  || { grep -E -B2 -A12 "error:|FAILED:" "$BUILD/build.log" | head -n 60; echo "FAIL: building ${TARGETS[*]} under ASan+UBSan"; exit 1; }
echo "built ${TARGETS[*]} under ASan+UBSan in $BUILD/bin ($(( $(date +%s) - start )) s)"
