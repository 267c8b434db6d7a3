#!/usr/bin/env bash
# editor.tls over loopback, as a user sets it up: the editor makes its self-signed
# certificate (key 0600) on first start and logs its SHA-256 fingerprint; a worker and a
# handheld pinning that fingerprint connect over TLS (the camera goes online, the handheld
# pairs and its vectors arrive); /api/state (which shows the fingerprint) and the programme's
# MJPEG stream are read over HTTPS with curl --cacert (and ffprobe when present); a wrong pin
# is refused with a one-line message, a plain worker and a plain HTTP client are refused with
# a message naming TLS, and the pinned worker stays online throughout.
set -uo pipefail
. "$(dirname "$0")/lib.sh"
require_programs roomcast-editor roomcast-worker roomcast-handheld
require_tools curl python3

make_room -e "s|^  listen: 127.0.0.1:$P1.*|  listen: 127.0.0.1:$P1\n  tls: {cert_file: $TMP/tls/editor.crt, key_file: $TMP/tls/editor.key}|"
grep -c "tls: {cert_file" "$TMP/room.yaml" >/dev/null || fail "could not add editor.tls to the room file"
start_editor --devices-file "$TMP/paired" --pair-window
[ -s "$TMP/tls/editor.crt" ] || fail "no certificate made at $TMP/tls/editor.crt"
[ "$(stat -c %a "$TMP/tls/editor.key")" = 600 ] || fail "key mode $(stat -c %a "$TMP/tls/editor.key")"
FP=$(sed -n 's/.*SHA-256 fingerprint \([0-9a-f]\{64\}\).*/\1/p' "$TMP/editor.log" | head -n 1)
[ ${#FP} -eq 64 ] || fail "no fingerprint line in the editor's log"
[ "$(grep -c "SHA-256 fingerprint" "$TMP/editor.log")" = 1 ] || fail "fingerprint not logged exactly once"
# The same fingerprint as openssl computes (when openssl is there).
if command -v openssl >/dev/null; then
  ofp=$(openssl x509 -in "$TMP/tls/editor.crt" -noout -fingerprint -sha256 | sed 's/.*=//; s/://g' | tr A-F a-f)
  [ "$ofp" = "$FP" ] || fail "logged fingerprint $FP, openssl says $ofp"
fi
echo "editor made its certificate (key 0600), fingerprint $FP"

# HTTPS: the certificate names 127.0.0.1, so curl verifies it with --cacert.
CURL=(curl -sf --max-time 5 --cacert "$TMP/tls/editor.crt")
state() { "${CURL[@]}" "https://127.0.0.1:$P2/api/state"; }
[ "$(state | jq_py "s['tls']['fingerprint_sha256']")" = "$FP" ] || fail "/api/state over HTTPS lacks the fingerprint"
[ "$(state | jq_py "s['tls']['enabled'] and s['tls']['http']")" = True ] || fail "/api/state tls flags"
plain_http=$(curl -s --max-time 5 "http://127.0.0.1:$P2/api/state")
echo "$plain_http" | grep -c "use https://" >/dev/null || fail "plain HTTP not told to use https ('$plain_http')"
echo "/api/state over HTTPS shows the fingerprint; plain HTTP is told to use https://"

# A worker pinning the fingerprint goes online.
"$BIN/roomcast-worker" --editor 127.0.0.1:$P1 --camera cam1 --tls-fingerprint "$FP" \
  --source "synthetic:$TMP/room.yaml?camera=cam1&seed=1" </dev/null >"$TMP/worker.log" 2>&1 &
pids+=($!)
cam_status() { state | jq_py "[c['status'] for c in s['cameras'] if c['id']=='cam1'][0]"; }
ok=0
for _ in $(seq 1 100); do
  sleep 0.2
  [ "$(cam_status 2>/dev/null)" != offline ] && [ -n "$(cam_status 2>/dev/null)" ] && { ok=1; break; }
done
[ $ok = 1 ] || fail "the pinned TLS worker did not go online"
grep -c "over TLS (certificate fingerprint pinned)" "$TMP/worker.log" >/dev/null || fail "worker does not say it pinned"
echo "worker cam1 online over TLS (pinned)"

# The programme over HTTPS: MJPEG parts arrive (curl), and ffprobe reads the stream.
"${CURL[@]}" --max-time 4 "https://127.0.0.1:$P2/stream.mjpg" -o "$TMP/stream.bin" 2>/dev/null
parts=$(grep -a -c -- "--roomcastframe" "$TMP/stream.bin")
[ "$parts" -ge 10 ] || fail "only $parts MJPEG parts over HTTPS in 4 s"
echo "programme over HTTPS: $parts MJPEG parts in 4 s"
if command -v ffprobe >/dev/null; then
  if ffprobe -v error -protocols 2>/dev/null | grep -c "^ *https$" >/dev/null; then
    probe=$(timeout 20 ffprobe -v error -tls_verify 0 -select_streams v:0 -show_entries stream=codec_name,width,height \
      -of csv=p=0 "https://127.0.0.1:$P2/stream.mjpg" 2>"$TMP/ffprobe.log")
    echo "$probe" | grep -c "^mjpeg," >/dev/null || fail "ffprobe over HTTPS: '$probe'"
    echo "ffprobe over HTTPS: $probe"
  else
    echo "ffprobe without https: skipped"
  fi
fi

# The handheld pins too: pairs with the code of --pair-window's window and its vectors arrive.
code=$(pairing_code 1)
"$BIN/roomcast-handheld" --editor "127.0.0.1:$P1" --no-keys --device-id tls-tablet --tls-fingerprint "$FP" \
  --source "synthetic:?trajectory=circle&speed_px=4&fps=30" --token-file "$TMP/t.token" \
  --pair "$code" --max-frames 60 >"$TMP/handheld.log" 2>&1 || fail "the pinned handheld failed to pair over TLS"
vectors=$(state | jq_py "s['handhelds']['counters']['vectors']")
[ "$vectors" -gt 20 ] || fail "handheld vectors over TLS: $vectors"
grep -c "over TLS" "$TMP/handheld.log" >/dev/null || fail "handheld does not say TLS"
echo "handheld paired over TLS (pinned): $vectors vectors"

# A wrong pin: refused with one line naming both fingerprints; nothing else is disturbed.
WRONG=$(printf '%064d' 0)
"$BIN/roomcast-handheld" --editor "127.0.0.1:$P1" --no-keys --device-id tls-tablet --tls-fingerprint "$WRONG" \
  --source "synthetic:?trajectory=circle&speed_px=4&fps=30" --token-file "$TMP/t.token" \
  --max-frames 60 >"$TMP/wrong-pin-handheld.log" 2>&1; rc=$?
[ $rc -ne 0 ] || fail "a handheld with a wrong pin ran"
grep -c "not the pinned $WRONG" "$TMP/wrong-pin-handheld.log" >/dev/null || fail "handheld wrong pin not explained"
timeout 4 "$BIN/roomcast-worker" --editor 127.0.0.1:$P1 --camera cam2 --tls-fingerprint "$WRONG" \
  --source "synthetic:$TMP/room.yaml?camera=cam2&seed=1" --duration-s 3 </dev/null >"$TMP/wrong-pin-worker.log" 2>&1
line=$(grep "not the pinned $WRONG" "$TMP/wrong-pin-worker.log" | head -n 1)
[ -n "$line" ] || fail "worker wrong pin not explained"
echo "$line" | grep -c "$FP" >/dev/null || fail "the wrong-pin message lacks the editor's fingerprint"
echo "wrong pin refused: ${line#*] }"

# A plain worker against the TLS editor: told in plain that TLS is required; closed.
timeout 4 "$BIN/roomcast-worker" --editor 127.0.0.1:$P1 --camera cam3 \
  --source "synthetic:$TMP/room.yaml?camera=cam3&seed=1" --duration-s 3 </dev/null >"$TMP/plain-worker.log" 2>&1
grep -c "requires TLS" "$TMP/plain-worker.log" >/dev/null || fail "plain worker not told TLS is required"
grep -c "plain (non-TLS) client" "$TMP/editor.log" >/dev/null || fail "editor did not log the plain client"
status3=$(state | jq_py "[c['status'] for c in s['cameras'] if c['id']=='cam3'][0]")
[ "$status3" = offline ] || fail "the plain worker's camera is '$status3'"
echo "plain worker refused: $(grep -m1 "requires TLS" "$TMP/plain-worker.log" | sed 's/.*reported an error: //')"

st=$(cam_status)
[ "$st" != offline ] || fail "the pinned worker went offline during the refusals"
refused=$(state | jq_py "s['tls']['refused']")
[ "$refused" -ge 3 ] || fail "tls.refused $refused, want >= 3"
"${CURL[@]}" "https://127.0.0.1:$P2/metrics" | grep -c "^roomcast_tls_refused_total" >/dev/null || fail "/metrics lacks roomcast_tls_refused_total"
echo "cam1 still $st; $refused connections refused (counted)"
echo "PASS"
