#!/usr/bin/env bash
# Runs the unit tests built by tests/asan/build.sh under ASan + UBSan: run.sh BUILD_DIR.
# Any ASan report (overflow, use after free, double free, leak) or UBSan report aborts that
# test program, so CTest shows it failed with the report in its output. Exits 77 when the
# build is absent.
set -uo pipefail
BUILD="${1:?build dir}"
[ -f "$BUILD/CTestTestfile.cmake" ] || { echo "SKIP: no ASan build in $BUILD (tests/asan/build.sh)"; exit 77; }
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# A leak suppression file, tests/asan/lsan.supp (one `leak:PATTERN` per line), is used when
# present: for libraries built without sanitizers that keep allocations until exit. There is
# none yet: no run has reached the end (see README, Building by hand).
[ -f "$(dirname "${BASH_SOURCE[0]}")/lsan.supp" ] &&
  export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/lsan.supp:print_suppressions=0}"
ctest --test-dir "$BUILD" -L unit -j "${ROOMCAST_JOBS:-$(nproc)}" --output-on-failure --timeout 900
