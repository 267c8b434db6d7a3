#!/usr/bin/env bash
# Connection flood on the editor port (CTest `lab.editor_conn_flood`, about 45 s): the editor
# runs under `prlimit --nofile=1024` with one real worker (synthetic camera, room secret); then
# conn_flood.py keeps 1100 connections open at once from four source addresses (127.0.0.2-5),
# each announcing a frame near the 8 MiB maximum (or 60 KiB) and trickling its body, reopened
# as soon as the editor closes them, for --attack-s seconds. During the attack the worker's
# connection is cut (ss -K) and the worker reconnects. Checks: the editor's VmRSS stays
# within --max-rss-growth-mb of its value before the attack (sampled every 0.25 s), the
# worker's next hello is served within 5 s of the cut, /api/state answers throughout, and
# after the attack nothing waits to authenticate, cam1 is online and /metrics counts the
# refusals. Prints the figures: connections accepted and refused (the attacker's view and the
# editor's /api/state `connections`), RSS and descriptors before / at most during / after,
# the worker's reconnect time without and with the attack.
#
# The editor and the worker run with the kernel's MemoryDenyWriteExecute
# (prctl(PR_SET_MDWE), Linux 6.3+), as deploy/systemd's units set it, when the kernel has it.
#
#   conn_flood.sh [--attack-s 20] [--connections 1100] [--sources 4] [--max-rss-growth-mb 32]
#
# Environment: ROOMCAST_BIN_DIR, ROOMCAST_SOURCE_DIR. Needs root (ss -K), python3, curl,
# prlimit, ss; loopback only. Exit 77 when one is missing.
set -uo pipefail
ATTACK_S=20 CONNECTIONS=1100 SOURCES=4 MAX_RSS_MB=32 RECONNECT_MAX_S=5
while [ $# -gt 0 ]; do
  case "$1" in
    --attack-s) ATTACK_S="$2"; shift 2 ;;
    --connections) CONNECTIONS="$2"; shift 2 ;;
    --sources) SOURCES="$2"; shift 2 ;;
    --max-rss-growth-mb) MAX_RSS_MB="$2"; shift 2 ;;
    -h|--help) sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "conn_flood.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
BIN="${ROOMCAST_BIN_DIR:?set ROOMCAST_BIN_DIR to the bin folder of a build}"
SRC="${ROOMCAST_SOURCE_DIR:?set ROOMCAST_SOURCE_DIR to the source tree}"
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
for p in roomcast-editor roomcast-worker; do
  [ -x "$BIN/$p" ] || { echo "SKIP: $p not built"; exit 77; }
done
[ "$(id -u)" = 0 ] || { echo "SKIP: needs root (ss -K cuts the worker's connection)"; exit 77; }
for tool in curl python3 prlimit ss; do
  command -v "$tool" > /dev/null || { echo "SKIP: $tool not installed"; exit 77; }
done

TMP="$(mktemp -d)"
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2> /dev/null; done
  sleep 0.3
  for pid in "${pids[@]}"; do kill -KILL "$pid" 2> /dev/null; done
  wait 2> /dev/null
  [ -n "${LAB_KEEP:-}" ] && echo "logs kept in $TMP" || rm -rf "$TMP"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
fail() { echo "FAIL: $*"; for f in "$TMP"/*.log; do echo "== $f"; tail -n 15 "$f"; done; exit 1; }

# W^X as the units set it: prctl(PR_SET_MDWE, PR_MDWE_REFUSE_EXEC_GAIN), inherited by exec.
MDWE=(python3 -c '
import ctypes, os, sys
ok = ctypes.CDLL(None, use_errno=True).prctl(65, 1, 0, 0, 0) == 0
open(sys.argv[1], "w").write("on" if ok else "off (kernel without PR_SET_MDWE)")
os.execv(sys.argv[2], sys.argv[2:])')

P1=$((20000 + RANDOM % 20000)); P2=$((P1 + 1))
. "$SRC/tests/lab/lib.sh"
lab_room_file "$P1" "$P2"
URL="http://127.0.0.1:$P2"
prlimit --nofile=1024:1024 -- "${MDWE[@]}" "$TMP/mdwe-editor" "$BIN/roomcast-editor" \
  --config "$TMP/room.yaml" --injector none --devices-file "$TMP/paired" --log-level info \
  > "$TMP/editor.log" 2>&1 &
EDITOR_PID=$!
pids+=($EDITOR_PID)
lab_wait_http "$URL" "$EDITOR_PID"
nofile=$(awk '/^Max open files/ {print $4}' /proc/$EDITOR_PID/limits)
state() { curl -sf --max-time 3 "$URL/api/state"; }
py() { python3 -c "import json,sys; s=json.load(sys.stdin); print($1)"; }
cam1() { state | py "next(c['status'] for c in s['cameras'] if c['id'] == 'cam1')" 2> /dev/null; }
rss_kb() { awk '/^VmRSS:/ {print $2}' /proc/$EDITOR_PID/status; }

WORKER_PID=""
start_worker() {
  "${MDWE[@]}" "$TMP/mdwe-worker" "$BIN/roomcast-worker" --editor "127.0.0.1:$P1" --camera cam1 \
    --secret-file "$TMP/room.key" --source "synthetic:$TMP/room.yaml?camera=cam1&seed=1" \
    --log-level warn < /dev/null >> "$TMP/worker.log" 2>&1 &
  WORKER_PID=$!
  pids+=($WORKER_PID)
}
# Cuts the worker's connection (ss -K: the kernel aborts its socket and resets the editor's)
# and sets RECONNECT_S to the seconds until the editor has served its next hello, or
# "timeout" after 30 s. (Not in a $(...) subshell: it sets a variable.)
RECONNECT_S=""
reconnect() {
  local before lport t0 now
  before=$(grep -c "Worker for cam1 connected" "$TMP/editor.log")
  lport=$(ss -tnpH "( dport = :$P1 )" | grep "pid=$WORKER_PID," | awk '{print $4}' | sed 's/.*://' | head -1)
  [ -n "$lport" ] || fail "the worker has no connection to the editor"
  t0=$(date +%s%N)
  ss -K "( sport = :$lport and dport = :$P1 )" > /dev/null 2>&1
  RECONNECT_S=timeout
  while :; do
    now=$(date +%s%N)
    if [ "$(grep -c "Worker for cam1 connected" "$TMP/editor.log")" -gt "$before" ]; then
      RECONNECT_S=$(awk -v d=$((now - t0)) 'BEGIN { printf "%.2f", d / 1e9 }')
      return
    fi
    [ $((now - t0)) -gt 30000000000 ] && return
    sleep 0.02
  done
}

start_worker
for _ in $(seq 1 300); do
  s=$(cam1); [ -n "$s" ] && [ "$s" != offline ] && break
  kill -0 $EDITOR_PID 2> /dev/null || fail "editor died"
  sleep 0.1
done
[ "$(cam1)" != offline ] || fail "the worker never came online"
reconnect
base_s=$RECONNECT_S
[ "$base_s" != timeout ] || fail "the worker did not reconnect without an attack"
sleep 2
rss_before=$(rss_kb)
fds_before=$(ls /proc/$EDITOR_PID/fd | wc -l)

echo "conn_flood: editor (nofile $nofile, MDWE $(cat "$TMP/mdwe-editor")) and worker cam1" \
  "(MDWE $(cat "$TMP/mdwe-worker")); $CONNECTIONS connections from $SOURCES addresses for ${ATTACK_S} s"
python3 "$HERE/conn_flood.py" --port "$P1" --connections "$CONNECTIONS" --sources "$SOURCES" \
  --duration-s "$ATTACK_S" --out "$TMP/attack.json" > "$TMP/attack.log" 2>&1 &
ATTACK_PID=$!
pids+=($ATTACK_PID)
# RSS and descriptors every 0.25 s while the attack runs.
( while kill -0 $ATTACK_PID 2> /dev/null; do
    echo "$(rss_kb) $(ls /proc/$EDITOR_PID/fd 2> /dev/null | wc -l)" >> "$TMP/samples"
    sleep 0.25
  done ) &
SAMPLER_PID=$!
pids+=($SAMPLER_PID)
sleep 3
reconnect
attack_s=$RECONNECT_S
api_fail=0
while kill -0 $ATTACK_PID 2> /dev/null; do
  state > /dev/null || api_fail=$((api_fail + 1))
  kill -0 $EDITOR_PID 2> /dev/null || fail "the editor died during the attack"
  sleep 0.5
done
wait $ATTACK_PID
wait $SAMPLER_PID 2> /dev/null
sleep 6  # past editor.handshake_timeout_s: whatever the attack left is gone
kill -0 $EDITOR_PID 2> /dev/null || fail "the editor died after the attack"
rss_after=$(rss_kb)
fds_after=$(ls /proc/$EDITOR_PID/fd | wc -l)
read -r rss_max fds_max < <(awk '{ if ($1 > r) r = $1; if ($2 > f) f = $2 } END { print r, f }' "$TMP/samples")
conn=$(state | py "json.dumps(s.get('connections', {}))") || fail "/api/state does not answer after the attack"
online=$(cam1)
refused_metric=$(curl -sf --max-time 3 "$URL/metrics" |
  awk '/^roomcast_connections_refused_total\{cap="address"\}/ {print $2}')
[ -n "$refused_metric" ] && [ "${refused_metric%.*}" -gt 0 ] ||
  fail "/metrics has no roomcast_connections_refused_total{cap=\"address\"} above 0 ('$refused_metric')"
attack=$(cat "$TMP/attack.json" 2> /dev/null) || fail "the attacker wrote no figures"

python3 - "$attack" "$conn" "$rss_before" "$rss_max" "$rss_after" "$fds_before" "$fds_max" \
  "$fds_after" "$base_s" "$attack_s" "$online" "$api_fail" "$MAX_RSS_MB" "$RECONNECT_MAX_S" << 'EOF'
import json, sys
a, c = json.loads(sys.argv[1]), json.loads(sys.argv[2])
rb, rm, ra, fb, fm, fa = (int(x) for x in sys.argv[3:9])
base, during, online, api_fail = sys.argv[9], sys.argv[10], sys.argv[11], int(sys.argv[12])
max_mb, max_s = float(sys.argv[13]), float(sys.argv[14])
print(f"attacker: {a['connects']} connects in {a['seconds']} s, most open at once {a['most_open']}; "
      f"refused at once {a['refused_at_once']}, closed with an Error {a['closed_with_error']}, "
      f"closed later {a['closed_later']}, connect errors {a['connect_errors']}")
g = lambda k: c.get(k, "n/a")  # an editor without the section (before the limits)
print(f"editor: waiting to authenticate now {g('unauthenticated')}; refused over the per-address "
      f"cap {g('refused_address_cap')}, over the total cap {g('refused_total_cap')}; "
      f"accept errors {g('accept_errors')} ({g('accept_backoffs')} backoff episodes)")
print(f"editor VmRSS: before {rb/1024:.1f} MB, max during {rm/1024:.1f} MB "
      f"({(rm-rb)/1024:+.1f} MB), after {ra/1024:.1f} MB; fds before {fb}, max {fm}, after {fa}")
print(f"worker reconnect: {base} s without the attack, {during} s during it; cam1 at the end: "
      f"{online}; /api/state failures during the attack: {api_fail}")
ok = True
if (rm - rb) / 1024 > max_mb:
    print(f"  VmRSS grew {(rm-rb)/1024:.1f} MB during the attack (limit {max_mb:g} MB)"); ok = False
if during == "timeout" or float(during) > max_s:
    print(f"  the worker took {during} s to reconnect during the attack (limit {max_s:g} s)"); ok = False
if online == "offline" or not online:
    print("  cam1 is not online after the attack"); ok = False
if api_fail:
    print(f"  /api/state failed {api_fail} times during the attack"); ok = False
if c.get("unauthenticated", 0) != 0:
    print(f"  {c['unauthenticated']} connections still wait to authenticate after the attack"); ok = False
if a["connects"] < 1100:
    print("  the attack made fewer connections than it should (is the editor listening?)"); ok = False
sys.exit(0 if ok else 1)
EOF
[ $? = 0 ] || fail "the editor did not hold (see above)"
echo "PASS"
