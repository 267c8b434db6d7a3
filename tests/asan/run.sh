#!/usr/bin/env bash
# Runs the unit tests of a sanitizer build (tests/fuzz/build.sh: clang, ASan + UBSan; or a
# tree of the `asan` preset): run.sh BUILD_DIR [ctest arguments, e.g. -R handheld].
# Any ASan report (overflow, use after free, double free, leak) or UBSan report aborts that
# test program, so CTest shows it failed with the report in its output. Exits 77 when the
# build or its unit tests are absent.
set -uo pipefail
BUILD="${1:?build dir}"
[ -f "$BUILD/CTestTestfile.cmake" ] || { echo "SKIP: no sanitizer build in $BUILD (tests/fuzz/build.sh)"; exit 77; }
compgen -G "$BUILD/bin/unit_*" >/dev/null || { echo "SKIP: no unit tests built in $BUILD"; exit 77; }
shift
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# A leak suppression file, tests/asan/lsan.supp (one `leak:PATTERN` per line), is used when
# present: for libraries built without sanitizers that keep allocations until exit. None is
# needed so far (OpenCV, protobuf, OpenSSL, spdlog leave no leak reports).
[ -f "$(dirname "${BASH_SOURCE[0]}")/lsan.supp" ] &&
  export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/lsan.supp:print_suppressions=0}"
ctest --test-dir "$BUILD" -L unit -j "${ROOMCAST_JOBS:-$(nproc)}" --output-on-failure --timeout 900 "$@"
