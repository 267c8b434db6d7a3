#!/usr/bin/env bash
# The editor as a user runs it: roomcast-editor with three synthetic roomcast-workers over
# loopback. Checks misuse exits, that every camera comes online and tracks, that the
# director puts a camera on air and only that one sends full frames, that /stream.mjpg is
# MJPEG that ffprobe reads, /api/state and /metrics, that a dead on-air worker is replaced
# and shown offline with a reason, and that SIGTERM stops the editor cleanly. Workers prove
# the room secret (editor.secret_file); a worker with the wrong key or none is refused and
# counted in /metrics while the others keep streaming; an insecure key file or a
# non-loopback listen without a secret stops the editor with file:line: key.
set -uo pipefail
. "$(dirname "$0")/lib.sh"
require_programs roomcast-editor roomcast-worker
require_tools curl

# Misuse: a missing option and a wrong value both exit 2 with one clear line.
"$BIN/roomcast-editor" >/dev/null 2>&1; [ $? -eq 2 ] || fail "no arguments should exit 2"
sed 's/min_shot_s: 2.0 /min_shot_s: two /' "$SRC/config/classroom.yaml" >"$TMP/bad.yaml"
err=$("$BIN/roomcast-editor" --config "$TMP/bad.yaml" 2>&1 >/dev/null); rc=$?
[ $rc -eq 2 ] || fail "bad config should exit 2 (got $rc)"
grep -q "bad.yaml:[0-9]*: director.min_shot_s" <<< "$err" || fail "bad config message lacks file:line: key: $err"

(umask 077 && head -c 32 /dev/urandom | base64 >"$TMP/room.key")
(umask 077 && head -c 32 /dev/urandom | base64 >"$TMP/wrong.key")
make_room -e "s|# secret_file: room.key .*|secret_file: $TMP/room.key|"
grep -q "^  secret_file: $TMP/room.key" "$TMP/room.yaml" || fail "could not set editor.secret_file"

# A key file others may read, and a non-loopback listen without a key: exit 2, file:line: key.
chmod 644 "$TMP/room.key"
err=$("$BIN/roomcast-editor" --config "$TMP/room.yaml" --injector none 2>&1 >/dev/null); rc=$?
[ $rc -eq 2 ] || fail "world-readable key should exit 2 (got $rc)"
grep -q "room.yaml:[0-9]*: editor.secret_file: .*mode 0644" <<< "$err" || fail "insecure key message: $err"
chmod 600 "$TMP/room.key"
sed -e "s/listen: 127.0.0.1:$P1/listen: 0.0.0.0:$P1/" -e "/^  secret_file:/d" "$TMP/room.yaml" >"$TMP/open.yaml"
err=$("$BIN/roomcast-editor" --config "$TMP/open.yaml" --injector none 2>&1 >/dev/null); rc=$?
[ $rc -eq 2 ] || fail "non-loopback listen without a secret should exit 2 (got $rc)"
grep -q "editor.listen 0.0.0.0 is not a loopback address" <<< "$err" || fail "open listen message: $err"
echo "insecure key and open listen refused: ok"
start_editor
declare -A WPID
for cam in cam1 cam2 cam3; do
  "$BIN/roomcast-worker" --editor 127.0.0.1:$P1 --camera $cam --secret-file "$TMP/room.key" \
    --source "synthetic:$TMP/room.yaml?camera=$cam&seed=1" </dev/null >"$TMP/worker-$cam.log" 2>&1 &
  WPID[$cam]=$!
  pids+=($!)
done

state() { curl -sf --max-time 3 "http://127.0.0.1:$P2/api/state"; }
ok=0
for _ in $(seq 1 60); do
  sleep 0.5
  s=$(state) || continue
  online=$(echo "$s" | jq_py "sum(1 for c in s['cameras'] if c['status']!='offline')")
  tracking=$(echo "$s" | jq_py "sum(1 for c in s['cameras'] if c['track_status']=='tracking')")
  frames=$(echo "$s" | jq_py "s['programme']['frames']")
  if [ "$online" = 3 ] && [ "$tracking" -ge 1 ] && [ "$frames" -gt 10 ]; then ok=1; break; fi
done
[ $ok = 1 ] || fail "cameras not online and tracking with a programme (online=$online tracking=$tracking frames=$frames)"
s=$(state)
on_air=$(echo "$s" | jq_py "s['on_air']")
[ -n "$on_air" ] || fail "nothing on air"
full=$(echo "$s" | jq_py "','.join(sorted(c['id'] for c in s['cameras'] if c['full_frames']))")
[ "$full" = "$on_air" ] || fail "full frames from '$full', expected only the on-air camera '$on_air'"
echo "on air: $on_air; full frames from: $full"

if command -v ffprobe >/dev/null; then
  probe=$(timeout 15 ffprobe -v error -f mpjpeg -show_entries stream=codec_name,width,height -of csv=p=0 \
    "http://127.0.0.1:$P2/stream.mjpg" 2>&1 | head -n1)
  [ "$probe" = "mjpeg,640,480" ] || fail "ffprobe on /stream.mjpg said '$probe'"
  echo "ffprobe /stream.mjpg: $probe"
fi
# The dashboard as a browser renders it from this editor's own /api/state: tracking pills,
# ellipses on the thumbnails, report ages.
CHROMIUM=$(command -v chromium || command -v chromium-browser || true)
if [ -n "$CHROMIUM" ]; then
  timeout 60 "$CHROMIUM" --headless --no-sandbox --disable-gpu --user-data-dir="$TMP/chromium" \
    --window-size=1280,900 --virtual-time-budget=4000 --dump-dom "http://127.0.0.1:$P2/" \
    > "$TMP/dom.html" 2> "$TMP/chromium.log" || fail "chromium --dump-dom failed"
  grep -c 'class="pill tracking">tracking' "$TMP/dom.html" > /dev/null || fail "no camera shown tracking"
  grep -c '<ellipse[^>]* cx="[0-9.]*"' "$TMP/dom.html" > /dev/null || fail "no tracked ellipse drawn"
  grep -c 'report [0-9]* ms ago' "$TMP/dom.html" > /dev/null || fail "no report age shown"
  echo "dashboard: $(grep -o 'class="pill tracking"' "$TMP/dom.html" | wc -l) camera(s) shown tracking"
fi
curl -sf --max-time 3 "http://127.0.0.1:$P2/metrics" | grep -c '^roomcast_programme_frames_total' > /dev/null \
  || fail "/metrics lacks roomcast_programme_frames_total"

# Impostors: a worker with the wrong key, one without a key. Both refused and counted; the
# three real workers stay online.
metric() { curl -sf --max-time 3 "http://127.0.0.1:$P2/metrics" | sed -n "s/^$1 \([0-9.e+]*\)$/\1/p"; }
"$BIN/roomcast-worker" --editor 127.0.0.1:$P1 --camera cam2 --secret-file "$TMP/wrong.key" \
  --source "synthetic:$TMP/room.yaml?camera=cam2&seed=1" </dev/null >"$TMP/impostor-key.log" 2>&1 &
pids+=($!)
"$BIN/roomcast-worker" --editor 127.0.0.1:$P1 --camera cam3 \
  --source "synthetic:$TMP/room.yaml?camera=cam3&seed=1" </dev/null >"$TMP/impostor-none.log" 2>&1 &
pids+=($!)
ok=0
for _ in $(seq 1 30); do
  sleep 0.3
  f=$(metric roomcast_auth_failures_total); u=$(metric roomcast_unauthenticated_total)
  if [ "${f%.*}" -ge 1 ] 2>/dev/null && [ "${u%.*}" -ge 1 ] 2>/dev/null; then ok=1; break; fi
done
[ $ok = 1 ] || fail "impostors not counted (auth_failures=$f unauthenticated=$u)"
grep -q "did not prove the room secret" "$TMP/impostor-key.log" || fail "wrong-key worker did not see a fake editor proof"
online=$(state | jq_py "sum(1 for c in s['cameras'] if c['status']!='offline')")
[ "$online" = 3 ] || fail "after the impostors only $online cameras online"
grep -q "Refused connection" "$TMP/editor.log" || fail "editor log lacks the refusal"
echo "impostors refused: auth_failures=$f unauthenticated=$u, 3 cameras online"

# The on-air worker dies: the camera goes offline with a reason and another takes over.
kill -KILL "${WPID[$on_air]}"
ok=0
for _ in $(seq 1 30); do
  sleep 0.3
  s=$(state) || continue
  now=$(echo "$s" | jq_py "s['on_air']")
  st=$(echo "$s" | jq_py "[c for c in s['cameras'] if c['id']=='$on_air'][0]['status']")
  reason=$(echo "$s" | jq_py "[c for c in s['cameras'] if c['id']=='$on_air'][0]['reason']")
  if [ "$now" != "$on_air" ] && [ "$st" = offline ] && [ -n "$reason" ]; then ok=1; break; fi
done
[ $ok = 1 ] || fail "after killing $on_air: on air '$now', its status '$st' ($reason)"
echo "after killing $on_air: on air $now; $on_air offline ($reason)"

stop_editor
grep -q "stopped" "$TMP/editor.log" || fail "editor log does not say it stopped"
echo "PASS"
