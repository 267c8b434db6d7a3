#!/usr/bin/env bash
# The pairing-code guesser (CTest lab.pairing_guesses): 10^4 wrong pairing codes against a
# running roomcast-editor over loopback, from 16 source addresses at once (127.0.0.2 to
# 127.0.0.17: every user may bind them, no root needed). The editor's window was opened with
# --pair-window; it must compare at most editor.pairing_max_failures (20 here) codes in that
# window, close it, refuse every request (counted), stay up, and the right code must still
# pair a handheld afterwards in a window an operator opens (SIGUSR1). Prints the figures
# (requests, seconds, how they were answered, the editor's RSS before and after).
# Needs python3 and curl (exit 77 without); about 20 s.
#
#   ROOMCAST_BIN_DIR=build/dev/bin ROOMCAST_SOURCE_DIR=. tests/lab/pairing_guesses.sh [--count N]
set -uo pipefail
COUNT=10000
while [ $# -gt 0 ]; do
  case "$1" in
    --count) COUNT=$2; shift 2 ;;
    *) echo "usage: $0 [--count N]" >&2; exit 2 ;;
  esac
done
SRC=${ROOMCAST_SOURCE_DIR:-$(cd "$(dirname "$0")/../.." && pwd)}
BIN=${ROOMCAST_BIN_DIR:-$SRC/build/dev/bin}
for t in python3 curl; do
  command -v $t > /dev/null || { echo "SKIP: $t is not installed"; exit 77; }
done
for p in roomcast-editor roomcast-handheld; do
  [ -x "$BIN/$p" ] || { echo "SKIP: $BIN/$p is not built"; exit 77; }
done
TMP=$(mktemp -d /tmp/roomcast-guess-XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2> /dev/null; done
  wait 2> /dev/null
  if [ "${LAB_KEEP:-0}" = 1 ]; then echo "logs kept in $TMP"; else rm -rf "$TMP"; fi
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  tail -n 20 "$TMP/editor.log" 2> /dev/null
  exit 1
}

P1=$((20000 + RANDOM % 20000)); P2=$((P1 + 1))
. "$SRC/tests/lab/lib.sh"
lab_room_file "$P1" "$P2" -e "s/pairing_code_s: [0-9.]*/pairing_code_s: 600/" \
  -e "s/pairing_max_failures: [0-9]*/pairing_max_failures: 20/" \
  -e "s/pairing_lockout_s: [0-9.]*/pairing_lockout_s: 1/"
grep -q "pairing_max_failures: 20" "$TMP/room.yaml" || fail "the room file has no pairing_max_failures"
URL="http://127.0.0.1:$P2"
"$BIN/roomcast-editor" --config "$TMP/room.yaml" --injector none --devices-file "$TMP/paired" \
  --pair-window > "$TMP/editor.log" 2>&1 &
EDITOR_PID=$!
pids+=($EDITOR_PID)
lab_wait_http "$URL" "$EDITOR_PID"
metric() { curl -sf --max-time 3 "$URL/metrics" | sed -n "s/^$1 //p"; }
state() { curl -sf --max-time 3 "$URL/api/state"; }
py() { python3 -c "import json,sys; s=json.load(sys.stdin); print($1)"; }
rss_kb() { sed -n 's/^VmRSS:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$EDITOR_PID/status"; }

code=$(lab_pairing_code 1)
[ -n "$code" ] || fail "--pair-window printed no code"
[ "$(state | py "s['pairing']['open']")" = True ] || fail "--pair-window opened no window"
rss0=$(rss_kb)
sources=$(seq -s, -f "127.0.0.%g" 2 17)
python3 "$SRC/tests/lab/guess.py" --editor "127.0.0.1:$P1" --count "$COUNT" --sources "$sources" \
  --avoid "$code" > "$TMP/guess.json" || fail "the guesser: $(cat "$TMP/guess.json")"
rss1=$(rss_kb)
kill -0 $EDITOR_PID 2> /dev/null || fail "the editor died under the guesses"
echo "guesses: $(cat "$TMP/guess.json")"
wrong=$(metric roomcast_pairing_wrong_codes_total)
refused=$(metric roomcast_pairing_failures_total)
echo "editor: $wrong wrong codes compared, $refused requests refused; RSS ${rss0} -> ${rss1} kB"
[ "$wrong" = 20 ] || fail "$wrong wrong codes compared in the window, want exactly 20 (pairing_max_failures)"
[ "$refused" = "$COUNT" ] || fail "$refused requests refused, want $COUNT"
python3 - "$TMP/guess.json" "$COUNT" << 'EOF' || fail "the guesser's answers"
import json, sys
g = json.load(open(sys.argv[1]))
want = int(sys.argv[2])
assert g["sent"] == want and g["wrong"] == 20 and g["ok"] == 0 and g["none"] == 0, g
assert g["closed"] + g["locked"] == want - 20, g
EOF
[ "$(state | py "s['pairing']['open'], s['pairing']['wrong_codes']")" = "False 20" ] \
  || fail "the window is not closed after 20 wrong codes: $(state | py "s['pairing']")"

# The right code of the closed window is refused; a window opened by SIGUSR1 pairs.
HH=("$BIN/roomcast-handheld" --editor "127.0.0.1:$P1" --no-keys --device-id lab-hh --name "lab handheld"
    --token-file "$TMP/hh.token" --source "synthetic:?trajectory=circle&speed_px=4&fps=30" --max-frames 10)
"${HH[@]}" --pair "$code" > "$TMP/closed.log" 2>&1 && fail "the closed window's code paired"
grep -q "pairing is closed" "$TMP/closed.log" || fail "the closed window's code: $(tail -n 3 "$TMP/closed.log")"
kill -USR1 $EDITOR_PID
code2=$(lab_pairing_code 2)
[ -n "$code2" ] || fail "SIGUSR1 printed no code"
t0=$(date +%s%N)
"${HH[@]}" --pair "$code2" > "$TMP/pair.log" 2>&1 || fail "the right code did not pair: $(tail -n 3 "$TMP/pair.log")"
echo "after the guesses, the right code of a new window paired in $(( ($(date +%s%N) - t0) / 1000000 )) ms (handheld run of 10 frames)"
[ "$(metric roomcast_pairings_total)" = 1 ] || fail "pairings_total"
[ "$(state | py "[d['id'] for d in s['paired_handhelds']]")" = "['lab-hh']" ] || fail "lab-hh not listed"
grep -v "^pairing code" "$TMP/editor.log" | grep -qE "$code|$code2" && fail "a pairing code is in the editor's log"
lines=$(wc -l < "$TMP/editor.log")
echo "editor log: $lines lines for $COUNT refused requests"
[ "$lines" -lt 200 ] || fail "$lines log lines: a guesser floods the log"
echo "PASS"
