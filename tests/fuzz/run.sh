#!/usr/bin/env bash
# Runs one libFuzzer target for a bounded time: run.sh BUILD_DIR TARGET [SECONDS]
# (default $ROOMCAST_FUZZ_SECONDS or 30), starting from the seed corpus tests/fuzz/corpus/TARGET
# (new inputs go to BUILD_DIR/corpus/TARGET, never into the source tree). A crash, a leak,
# an ASan/UBSan report or a timeout fails the test and leaves the input in
# BUILD_DIR/artifacts/; reproduce with: BUILD_DIR/bin/fuzz_TARGET ARTIFACT. Exits 77 when
# the target was not built (no clang).
set -uo pipefail
SRC="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="${1:?build dir}"
TARGET="${2:?target}"
SECONDS_BUDGET="${3:-${ROOMCAST_FUZZ_SECONDS:-30}}"
EXE=""
for c in "$BUILD/bin/fuzz_$TARGET" "$BUILD/tests/fuzz/fuzz_$TARGET"; do
  [ -x "$c" ] && { EXE="$c"; break; }
done
[ -n "$EXE" ] || { echo "SKIP: fuzz_$TARGET not built (tests/fuzz/build.sh needs clang)"; exit 77; }
WORK="$BUILD/corpus/$TARGET"
ART="$BUILD/artifacts"
mkdir -p "$WORK" "$ART"
export ROOMCAST_SOURCE_DIR="$SRC"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
"$EXE" -max_total_time="$SECONDS_BUDGET" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
  -print_final_stats=1 -artifact_prefix="$ART/$TARGET-" "$WORK" "$SRC/tests/fuzz/corpus/$TARGET" \
  >"$BUILD/fuzz-$TARGET.log" 2>&1
rc=$?
grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb|^#[0-9]+.*DONE" "$BUILD/fuzz-$TARGET.log" | tail -n 3
if [ $rc -ne 0 ]; then
  tail -n 40 "$BUILD/fuzz-$TARGET.log"
  echo "FAIL: fuzz_$TARGET found a problem (exit $rc); inputs in $ART"
  exit 1
fi
echo "fuzz_$TARGET: no finding in ${SECONDS_BUDGET} s ($(ls "$WORK" | wc -l) corpus inputs)"
