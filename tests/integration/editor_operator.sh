#!/usr/bin/env bash
# The operator overrules the director on a running editor (roomcast-editor and three
# synthetic roomcast-workers over loopback), as the dashboard's buttons and curl do it:
# POST /api/operator pins a camera that is not on air (a cut with the reason "operator"),
# "wide" shows the wide camera, "auto" gives the programme back to the director; malformed
# JSON, an unknown mode or camera, a missing X-Requested-With header and GET are refused with
# their 4xx and counted; a pinned camera whose worker dies gives way to the wide shot (mode
# wide, with a note); the dashboard shows the mode; a restarted editor starts in auto.
set -uo pipefail
. "$(dirname "$0")/lib.sh"
require_programs roomcast-editor roomcast-worker
require_tools curl

make_room
start_editor
declare -A WPID
start_worker() {
  "$BIN/roomcast-worker" --editor 127.0.0.1:$P1 --camera "$1" \
    --source "synthetic:$TMP/room.yaml?camera=$1&seed=2" </dev/null >>"$TMP/worker-$1.log" 2>&1 &
  WPID[$1]=$!
  pids+=($!)
}
for cam in cam1 cam2 cam3; do start_worker $cam; done

state() { curl -sf --max-time 5 "http://127.0.0.1:$P2/api/state"; }
# post BODY [CURL_ARG...]: prints "STATUS BODY".
post() {
  local body=$1
  shift
  curl -s --max-time 5 -o "$TMP/answer.json" -w '%{http_code}' "$@" -d "$body" \
    "http://127.0.0.1:$P2/api/operator"
}
wait_online() {
  local s online
  for _ in $(seq 1 80); do
    sleep 0.5
    s=$(state) || continue
    online=$(echo "$s" | jq_py "sum(1 for c in s['cameras'] if c['status']!='offline')")
    [ "$online" = "$1" ] && [ -n "$(echo "$s" | jq_py "s['on_air']")" ] && return 0
  done
  fail "not $1 cameras online with a camera on air"
}
H=(-H 'X-Requested-With: roomcast')
wait_online 3
s=$(state)
[ "$(echo "$s" | jq_py "s['operator']['mode']")" = auto ] || fail "the editor does not start in auto"
# Pin a camera that is not on air (the director may cut to it just before: then the other).
for pin in cam2 cam3; do
  code=$(post "{\"mode\":\"pin\",\"camera\":\"$pin\"}" "${H[@]}")
  [ "$code" = 200 ] || fail "pin $pin answered $code: $(cat "$TMP/answer.json")"
  grep -q ": cut " "$TMP/answer.json" && break
done
s=$(state)
[ "$(echo "$s" | jq_py "s['on_air']")" = $pin ] || fail "pinned $pin is not on air"
[ "$(echo "$s" | jq_py "s['operator']['mode'] + ' ' + s['operator']['pinned']")" = "pin $pin" ] ||
  fail "state's operator section: $(echo "$s" | jq_py "s['operator']")"
[ "$(echo "$s" | jq_py "s['cuts'][-1]['reason'] + ' ' + s['cuts'][-1]['to']")" = "operator $pin" ] ||
  fail "no operator cut to $pin: $(echo "$s" | jq_py "s['cuts'][-1]")"
grep -q "Operator 127.0.0.1:[0-9]* (loopback, no token configured): pin $pin" "$TMP/editor.log" ||
  fail "no log line for the pin"
echo "pin $pin: on air, cut reason operator, logged: ok"

# Bad requests: refused with their status, counted, nothing changes.
for case in '{"mode":|400' '{"mode":"solo"}|400' '{"mode":"pin"}|400' \
            '{"mode":"pin","camera":"cam9"}|404' '{"mode":"wide","camera":"cam1"}|400'; do
  code=$(post "${case%|*}" "${H[@]}")
  [ "$code" = "${case#*|}" ] || fail "${case%|*} answered $code, expected ${case#*|}"
  grep -q '"error"' "$TMP/answer.json" || fail "${case%|*}: no error in $(cat "$TMP/answer.json")"
done
code=$(post '{"mode":"wide"}')
[ "$code" = 403 ] || fail "a POST without X-Requested-With answered $code"
code=$(curl -s --max-time 5 -o /dev/null -w '%{http_code}' "http://127.0.0.1:$P2/api/operator")
[ "$code" = 405 ] || fail "GET /api/operator answered $code"
s=$(state)
[ "$(echo "$s" | jq_py "s['operator']['refused']")" = 5 ] || fail "editor refusals not counted"
[ "$(echo "$s" | jq_py "s['http']['operator_refused']")" = 2 ] || fail "http refusals not counted"
[ "$(echo "$s" | jq_py "s['on_air']")" = $pin ] || fail "a refused request changed the programme"
# Read the whole page first: grep -q exits at its match, and curl's write to the closed pipe
# would then fail the pipeline (pipefail).
metrics=$(curl -sf --max-time 5 "http://127.0.0.1:$P2/metrics")
grep -q '^roomcast_operator_refused_total 5' <<< "$metrics" ||
  fail "roomcast_operator_refused_total is not 5"
echo "bad requests refused (400, 404, 403, 405) and counted: ok"

# The dashboard shows the mode and the pinned camera.
CHROMIUM=$(command -v chromium || command -v chromium-browser || true)
if [ -n "$CHROMIUM" ]; then
  timeout 60 "$CHROMIUM" --headless --no-sandbox --disable-gpu --user-data-dir="$TMP/chromium" \
    --window-size=1280,900 --virtual-time-budget=4000 --dump-dom "http://127.0.0.1:$P2/" \
    > "$TMP/dom.html" 2> "$TMP/chromium.log" || fail "chromium --dump-dom failed"
  grep -q "id=\"op-mode\">MANUAL · pinned $pin<" "$TMP/dom.html" || fail "the dashboard does not show the pin"
  grep -q '<button class="pin active"[^>]*>pinned<' "$TMP/dom.html" || fail "no pinned button"
  echo "dashboard shows MANUAL · pinned $pin: ok"
fi

# The pinned camera's worker dies: the wide camera, mode wide (still manual), with a note.
kill -TERM ${WPID[$pin]}
wait ${WPID[$pin]} 2>/dev/null
ok=0
for _ in $(seq 1 40); do
  sleep 0.25
  s=$(state) || continue
  [ "$(echo "$s" | jq_py "s['on_air'] + ' ' + s['operator']['mode']")" = "cam1 wide" ] && { ok=1; break; }
done
[ $ok = 1 ] || fail "pinned $pin offline: not the wide shot: $(echo "$s" | jq_py "s['on_air'], s['operator']")"
echo "$s" | jq_py "s['operator']['note']" | grep -q "$pin (pinned) went offline" || fail "no note"
echo "pinned camera offline: wide camera cam1, mode wide: ok"

start_worker $pin
wait_online 3
code=$(post '{"mode":"auto"}' "${H[@]}")
[ "$code" = 200 ] || fail "auto answered $code"
s=$(state)
[ "$(echo "$s" | jq_py "s['operator']['mode']")" = auto ] || fail "not back in auto"
[ "$(echo "$s" | jq_py "s['on_air'] == s['operator']['automatic']")" = True ] ||
  fail "auto: on air is not the director's choice"
code=$(post '{"mode":"wide"}' "${H[@]}")
[ "$code" = 200 ] && [ "$(state | jq_py "s['on_air']")" = cam1 ] || fail "wide: cam1 not on air ($code)"
echo "auto and wide: ok"

# A restarted editor starts in auto.
stop_editor
start_editor
for _ in $(seq 1 40); do sleep 0.25; s=$(state) && break; done
[ "$(echo "$s" | jq_py "s['operator']['mode']")" = auto ] || fail "restarted editor not in auto"
echo "restarted editor: auto: ok"
echo "PASS"
