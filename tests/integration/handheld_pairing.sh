#!/usr/bin/env bash
# Pairing a handheld with roomcast-editor over loopback, as a user does it: an unpaired
# handheld is refused (exit 3) and moves nothing; pairing is closed until SIGUSR1 opens a
# window, whose code the editor prints on standard output only (never in its log); a wrong
# code is refused and locks the address out for pairing_lockout_s (even the right code is
# refused meanwhile); then the code pairs it (token saved 0600, device listed in /api/state)
# and the window closes; later runs authenticate with the token and their vectors reach the
# mouse service; `roomcast-editor --revoke ID` ends the running session (exit 3) and removes
# the device, and so does the dashboard's revoke button (POST /api/handhelds/ID/revoke with
# X-Requested-With); the dashboard's "open pairing" (POST /api/pairing/open) opens a window.
set -uo pipefail
. "$(dirname "$0")/lib.sh"
require_programs roomcast-editor roomcast-handheld
require_tools curl

make_room -e "s/pairing_lockout_s: [0-9.]*/pairing_lockout_s: 1/"
start_editor --devices-file "$TMP/paired"
state() { curl -sf --max-time 3 "http://127.0.0.1:$P2/api/state"; }
vectors() { state | jq_py "s['handhelds']['counters']['vectors']"; }
HH=("$BIN/roomcast-handheld" --editor "127.0.0.1:$P1" --no-keys --device-id tablet-1 --name "Tablet 1"
    --source "synthetic:?trajectory=circle&speed_px=4&fps=30")

# Not paired: refused with exit 3, and nothing reached the mouse service.
"${HH[@]}" --token-file "$TMP/none.token" --max-frames 150 >"$TMP/unpaired.log" 2>&1; rc=$?
[ $rc -eq 3 ] || fail "unpaired handheld: exit $rc, want 3"
grep -q "pair it first" "$TMP/unpaired.log" || fail "unpaired handheld not told to pair"
[ "$(vectors)" = 0 ] || fail "an unpaired handheld's vectors reached the mouse service"
echo "unpaired handheld refused, 0 vectors"

# A malformed code is misuse (exit 2); a wrong code is refused (exit 3).
"${HH[@]}" --pair 12ab --token-file "$TMP/t.token" >"$TMP/misuse.log" 2>&1; rc=$?
[ $rc -eq 2 ] || fail "--pair 12ab: exit $rc, want 2"
# Pairing is closed by default: a code is refused without being compared.
[ "$(state | jq_py "s['pairing']['open']")" = False ] || fail "pairing open at start"
"${HH[@]}" --pair 123456 --token-file "$TMP/t.token" --max-frames 150 >"$TMP/closed.log" 2>&1; rc=$?
[ $rc -eq 3 ] || fail "pairing while closed: exit $rc, want 3"
grep -q "pairing is closed" "$TMP/closed.log" || fail "the handheld was not told pairing is closed"
echo "pairing closed by default: refused"
# SIGUSR1 opens a window; its code is on the editor's standard output, not in its log.
kill -USR1 $EDITOR_PID
code=$(pairing_code 1)
[ "$(state | jq_py "s['pairing']['open']")" = True ] || fail "SIGUSR1 opened no window"
grep -v "^pairing code $code valid" "$TMP/editor.log" | grep -q "$code" && fail "the code $code is in the editor's log"
wrong=$(printf '%06d' $(( (10#$code + 1) % 1000000 )))
"${HH[@]}" --pair "$wrong" --token-file "$TMP/t.token" --max-frames 150 >"$TMP/wrong.log" 2>&1; rc=$?
[ $rc -eq 3 ] || fail "wrong code: exit $rc, want 3"
grep -q "pairing refused" "$TMP/wrong.log" || fail "wrong code not reported"
[ -e "$TMP/t.token" ] && fail "a token was saved after a wrong code"
# Locked out (pairing_lockout_s 1 here): even the right code is refused at once.
"${HH[@]}" --pair "$code" --token-file "$TMP/t.token" --max-frames 150 >"$TMP/locked.log" 2>&1; rc=$?
[ $rc -eq 3 ] || fail "right code while locked out: exit $rc, want 3"
grep -q "too many wrong pairing codes from this address" "$TMP/locked.log" || fail "lockout not reported"
echo "wrong code $wrong refused; the address locked out"
sleep 1.2

# The right code pairs; the token is saved with mode 0600.
"${HH[@]}" --pair "$code" --token-file "$TMP/t.token" --max-frames 60 >"$TMP/pair.log" 2>&1; rc=$?
[ $rc -eq 0 ] || fail "pairing run: exit $rc"
[ "$(stat -c %a "$TMP/t.token")" = 600 ] || fail "token mode $(stat -c %a "$TMP/t.token")"
[ "$(stat -c %a "$TMP/paired")" = 600 ] || fail "devices file mode $(stat -c %a "$TMP/paired")"
paired=$(state | jq_py "','.join(d['id'] for d in s['paired_handhelds'])")
[ "$paired" = tablet-1 ] || fail "paired handhelds '$paired'"
v1=$(vectors)
[ "$v1" -gt 30 ] || fail "paired handheld's vectors: $v1"
[ "$(state | jq_py "s['pairing']['open'], s['pairing']['code']")" = "False " ] || fail "the window stayed open after a pairing"
echo "paired tablet-1 with $code: $v1 vectors reached the mouse service"

# A later run authenticates with the token alone; revoking it ends that session.
"${HH[@]}" --token-file "$TMP/t.token" >"$TMP/again.log" 2>&1 &
HPID=$!
pids+=($HPID)
ok=0
for _ in $(seq 1 50); do
  sleep 0.2
  c=$(state | jq_py "[d['connected'] for d in s['paired_handhelds']]") || continue
  [ "$c" = "[True]" ] && { ok=1; break; }
done
[ $ok = 1 ] || fail "the token run did not connect ($c)"
"$BIN/roomcast-editor" --config "$TMP/room.yaml" --devices-file "$TMP/paired" --list-paired | grep -c "^tablet-1" > /dev/null \
  || fail "--list-paired lacks tablet-1"
"$BIN/roomcast-editor" --config "$TMP/room.yaml" --devices-file "$TMP/paired" --revoke nobody >/dev/null 2>&1
[ $? -eq 1 ] || fail "--revoke of an unknown id should exit 1"
"$BIN/roomcast-editor" --config "$TMP/room.yaml" --devices-file "$TMP/paired" --revoke tablet-1 \
  >"$TMP/revoke.log" 2>&1 || fail "--revoke tablet-1 failed"
for _ in $(seq 1 50); do kill -0 $HPID 2>/dev/null || break; sleep 0.1; done
kill -0 $HPID 2>/dev/null && fail "the revoked handheld still runs 5 s later"
wait $HPID; rc=$?
[ $rc -eq 3 ] || fail "revoked handheld: exit $rc, want 3"
grep -q "revoked" "$TMP/again.log" || fail "the handheld was not told it was revoked"
[ "$(state | jq_py "len(s['paired_handhelds'])")" = 0 ] || fail "tablet-1 still listed"
m=$(curl -sf --max-time 3 "http://127.0.0.1:$P2/metrics")
grep -q '^roomcast_pairings_total 1' <<< "$m" || fail "/metrics pairings"
grep -q '^roomcast_pairing_failures_total 3' <<< "$m" || fail "/metrics pairing failures"
grep -q '^roomcast_pairing_wrong_codes_total 1' <<< "$m" || fail "/metrics wrong pairing codes"
grep -Eq '^roomcast_unauthenticated_total [1-9]' <<< "$m" || fail "/metrics unauthenticated"
echo "revoked tablet-1: session closed, exit 3; metrics counted"

# The dashboard's revoke button: POST /api/handhelds/ID/revoke with X-Requested-With (a POST
# without it, as a form on another site would send, is refused), ends the session too.
# The dashboard's "open pairing" button: POST /api/pairing/open with X-Requested-With.
rc=$(curl -s -o /dev/null -w '%{http_code}' -X POST "http://127.0.0.1:$P2/api/pairing/open")
[ "$rc" = 403 ] || fail "a pairing POST without X-Requested-With answered $rc, want 403"
code=$(curl -sf -X POST -H "X-Requested-With: roomcast" "http://127.0.0.1:$P2/api/pairing/open" | jq_py "s['code']") \
  || fail "the dashboard's pairing POST failed"
[ "$(pairing_code 2)" = "$code" ] || fail "the dashboard's window code is not the one printed"
HH2=("$BIN/roomcast-handheld" --editor "127.0.0.1:$P1" --no-keys --device-id tablet-2 --name "Tablet 2"
     --source "synthetic:?trajectory=circle&speed_px=4&fps=30" --token-file "$TMP/t2.token")
"${HH2[@]}" --pair "$code" --max-frames 30 >"$TMP/pair2.log" 2>&1 || fail "pairing tablet-2 failed"
"${HH2[@]}" >"$TMP/again2.log" 2>&1 &
HPID=$!
pids+=($HPID)
ok=0
for _ in $(seq 1 50); do
  sleep 0.2
  c=$(state | jq_py "[d['connected'] for d in s['paired_handhelds'] if d['id'] == 'tablet-2']") || continue
  [ "$c" = "[True]" ] && { ok=1; break; }
done
[ $ok = 1 ] || fail "tablet-2 did not connect ($c)"
rc=$(curl -s -o /dev/null -w '%{http_code}' -X POST "http://127.0.0.1:$P2/api/handhelds/tablet-2/revoke")
[ "$rc" = 403 ] || fail "a revoke POST without X-Requested-With answered $rc, want 403"
kill -0 $HPID 2>/dev/null || fail "the refused POST ended tablet-2's session"
body=$(curl -sf -X POST -H "X-Requested-With: roomcast" "http://127.0.0.1:$P2/api/handhelds/tablet-2/revoke") \
  || fail "the dashboard's revoke POST failed"
echo "$body" | grep -c '"revoked":true' > /dev/null || fail "revoke answer: $body"
for _ in $(seq 1 50); do kill -0 $HPID 2>/dev/null || break; sleep 0.1; done
kill -0 $HPID 2>/dev/null && fail "tablet-2 still runs 5 s after the dashboard revoked it"
wait $HPID; rc=$?
[ $rc -eq 3 ] || fail "tablet-2 revoked from the dashboard: exit $rc, want 3"
[ "$(state | jq_py "len(s['paired_handhelds'])")" = 0 ] || fail "tablet-2 still listed"
grep -c "Dashboard asks to revoke handheld tablet-2" "$TMP/editor.log" > /dev/null || fail "the editor log lacks the revoke"
echo "revoked tablet-2 from the dashboard's POST: session closed, exit 3 (a POST without the header: 403)"
echo "PASS"
