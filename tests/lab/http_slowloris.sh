#!/usr/bin/env bash
# HTTP slowloris (CTest lab.http_slowloris): 500 connections from 50 loopback addresses
# trickle header bytes at the HTTP port (one byte a second each, never a whole request,
# reopened when closed) while the dashboard reads /api/state with the token twice a second
# and two MJPEG viewers watch the programme (one from the start, one opened during the
# attack). It prints what the real users saw without and with the attack (state latency
# p50/p95/max, failures, viewer frames per second) and the server's counters; it fails when
# a state request fails during the attack, its p95 exceeds 1 s, a viewer gets no frames or
# less than half the frame rate it had without the attack, or more connections wait
# unauthenticated than the cap (32).
# The server is roomcast-http-demo (the editor's HTTP output fed with generated frames) with
# a token, on 127.0.0.1:8080 in a network namespace of its own (only its loopback: the
# machine's ports and network are untouched). Needs root and `ip netns` (else exit 77) and
# python3. About 45 s. LAB_KEEP=1 keeps the logs.
set -uo pipefail
BIN="${ROOMCAST_BIN_DIR:?}"
SRC="${ROOMCAST_SOURCE_DIR:?}"
LAB="$SRC/tests/lab"
[ -x "$BIN/roomcast-http-demo" ] || { echo "SKIP: roomcast-http-demo not built"; exit 77; }
[ "$(id -u)" = 0 ] || { echo "SKIP: the slowloris lab needs root (a network namespace)"; exit 77; }
for tool in ip python3 curl; do
  command -v "$tool" > /dev/null || { echo "SKIP: $tool not installed"; exit 77; }
done
BASELINE_S="${LAB_BASELINE_S:-8}"
ATTACK_S="${LAB_ATTACK_S:-25}"

NS="rcs$$"
TMP="$(mktemp -d)"
cleanup() {
  local pid
  for pid in $(ip netns pids "$NS" 2> /dev/null); do kill -TERM "$pid" 2> /dev/null; done
  sleep 0.3
  for pid in $(ip netns pids "$NS" 2> /dev/null); do kill -KILL "$pid" 2> /dev/null; done
  wait 2> /dev/null
  ip netns del "$NS" 2> /dev/null
  if [ "${LAB_KEEP:-0}" = 1 ]; then echo "logs kept in $TMP"; else rm -rf "$TMP"; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM
fail() {
  echo "FAIL: $*"
  [ -e "$TMP/demo.log" ] && { echo "== demo.log"; tail -n 15 "$TMP/demo.log"; }
  exit 1
}
in_ns() { ip netns exec "$NS" "$@"; }

ip netns add "$NS" || fail "ip netns add"
in_ns ip link set lo up || fail "lo up"
TOKEN="lab-$(python3 -c 'import secrets; print(secrets.token_hex(16))')"
( umask 077; echo "$TOKEN" > "$TMP/http.token" )
cat > "$TMP/room.yaml" << EOF
name: slowloris-lab
cameras:
  - id: cam1
  - id: cam2
editor:
  http: 127.0.0.1:8080
  http_token_file: http.token
EOF
in_ns "$BIN/roomcast-http-demo" --config "$TMP/room.yaml" --log-level warn > "$TMP/url" 2> "$TMP/demo.log" &
for _ in $(seq 100); do grep -q '^dashboard: ' "$TMP/url" 2> /dev/null && break; sleep 0.1; done
grep -q "^dashboard: http://127.0.0.1:8080/?token=$TOKEN\$" "$TMP/url" \
  || fail "the demo printed no dashboard URL with the token: $(cat "$TMP/url")"
URL=http://127.0.0.1:8080
in_ns curl -sf -o /dev/null "$URL/api/state?token=$TOKEN" || fail "the demo does not answer"

probe() { in_ns python3 "$LAB/slowloris.py" probe --url "$URL" --token "$TOKEN" --duration-s "$1"; }
echo "== without the attack (${BASELINE_S} s)"
probe "$BASELINE_S" > "$TMP/baseline.json" || fail "the baseline probe failed"
cat "$TMP/baseline.json"

echo "== 500 slowloris connections from 50 addresses (${ATTACK_S} s)"
in_ns python3 "$LAB/slowloris.py" attack --target 127.0.0.1:8080 --connections 500 --sources 50 \
  --duration-s $((ATTACK_S + 10)) > "$TMP/attack.json" &
ATTACK_PID=$!
sleep 4  # the attack at full strength before the users are measured
probe "$ATTACK_S" > "$TMP/during.json" &
PROBE_PID=$!
# Meanwhile the connections waiting unauthenticated, every 2 s (the gauge counts this curl too).
: > "$TMP/waiting.txt"
for _ in $(seq $((ATTACK_S / 2 - 1))); do
  sleep 2
  if in_ns curl -sf --max-time 5 -H "Authorization: Bearer $TOKEN" "$URL/metrics" > "$TMP/m.txt"; then
    cp "$TMP/m.txt" "$TMP/metrics.txt"
    sed -n 's/^roomcast_http_unauthenticated_connections //p' "$TMP/m.txt" >> "$TMP/waiting.txt"
  else
    echo unreachable >> "$TMP/waiting.txt"
  fi
done
wait "$PROBE_PID" || fail "the probe during the attack failed"
touch "$TMP/metrics.txt"
cat "$TMP/during.json"
wait "$ATTACK_PID"
echo "attacker: $(cat "$TMP/attack.json")"
echo "waiting unauthenticated, every 2 s: $(tr '\n' ' ' < "$TMP/waiting.txt")"
grep -E '^roomcast_http_(unauthenticated_closed|connections_rejected|refused)' "$TMP/metrics.txt"

python3 - "$TMP/baseline.json" "$TMP/during.json" "$TMP/attack.json" "$TMP/metrics.txt" \
  "$TMP/waiting.txt" << 'PY'
import json, re, sys
base, during, attack = (json.load(open(p)) for p in sys.argv[1:4])
metrics = open(sys.argv[4]).read()
samples = open(sys.argv[5]).read().split()
waiting = [float(x) for x in samples if x != "unreachable"]
def metric(name):
    m = re.search(r"^" + re.escape(name) + r" (\S+)$", metrics, re.M)
    return float(m.group(1)) if m else None
problems = []
if during["state_failures"]:
    problems.append(f"{during['state_failures']} /api/state requests failed during the attack")
if during.get("state_ms", {}).get("p95", 1e9) > 1000:
    problems.append(f"/api/state p95 {during.get('state_ms')} ms > 1000 ms")
base_fps = base["viewers"].get("from_start", {}).get("fps", 0)
for name, v in during["viewers"].items():
    if "error" in v or v.get("frames", 0) == 0:
        problems.append(f"viewer {name}: {v}")
    elif v["fps"] < 0.5 * base_fps:
        problems.append(f"viewer {name}: {v['fps']} fps < half of {base_fps} fps without the attack")
if "unreachable" in samples:
    problems.append(f"/metrics unreachable {samples.count('unreachable')} times of {len(samples)}")
if not waiting or max(waiting) > 32 + 1:  # + this curl
    problems.append(f"connections waiting unauthenticated {waiting} (cap 32)")
closed = (metric('roomcast_http_unauthenticated_closed_total{reason="cap"}') or 0) + \
         (metric('roomcast_http_unauthenticated_closed_total{reason="header_timeout"}') or 0)
if attack["connects"] < 500 or closed == 0:
    problems.append(f"the attack did not run: {attack}, {closed} closed")
print(f"dashboard /api/state: without {base.get('state_ms')} ms, during {during.get('state_ms')} ms, "
      f"{during['state_ok']} ok, {during['state_failures']} failed; viewers fps without "
      f"{base_fps}, during {[v.get('fps') for v in during['viewers'].values()]}; "
      f"{attack['connects']} attacker connections, {attack['closed_by_server']} closed by the server, "
      f"at most {attack['max_open']} open at once; waiting unauthenticated at most {max(waiting or [0]):.0f}")
for p in problems:
    print("problem:", p)
sys.exit(1 if problems else 0)
PY
[ $? -eq 0 ] || fail "the dashboard or a viewer suffered from the slowloris"
echo "PASS"
