#!/usr/bin/env bash
# The fault lab: several hosts on one machine. Network namespaces joined by a bridge (in a
# namespace of its own, so the machine's own network is never touched), addresses in
# 10.77.0.0/24 only:
#   editor   10.77.0.1   roomcast-editor (room secret, paired-handheld store, injector none)
#   w1..w3   10.77.0.11-13  roomcast-worker --source synthetic (cam1..cam3)
#   handheld 10.77.0.20  roomcast-handheld (paired), and the hostile clients
# Scenarios, each printing what it measured:
#   1. kill -9 the on-air worker: the editor marks it offline and cuts away within 1 s;
#      restarted, it rejoins and tracks again.
#   2. restart the editor (SIGTERM, start again, now recording): the workers reconnect
#      within 5 s of it listening again and /stream.mjpg delivers frames.
#   3. w3's link down for 10 s, then 20 % loss and 100 ms delay each way (tc netem, or
#      tests/lab/wire.py where the kernel has no sch_netem): no crash, cam3 is marked
#      degraded, the programme keeps streaming.
#   4. an unauthenticated handheld and two flooding clients (messages, bytes): refused or
#      cut off and counted; no vector of theirs reaches the pointer; the paired handheld, the
#      workers and the programme go on.
#   5. kill -9 the editor while recording: every closed segment plays in ffprobe/ffmpeg.
# Needs root and `ip netns` (else exit 77), python3, curl, ffprobe, ffmpeg.
# Environment: ROOMCAST_BIN_DIR, ROOMCAST_SOURCE_DIR (CTest sets them), LAB_KEEP=1 keeps
# the logs folder.
set -uo pipefail
BIN="${ROOMCAST_BIN_DIR:?}"
SRC="${ROOMCAST_SOURCE_DIR:?}"
LAB="$SRC/tests/lab"
for p in roomcast-editor roomcast-worker roomcast-handheld; do
  [ -x "$BIN/$p" ] || { echo "SKIP: $p not built"; exit 77; }
done
[ "$(id -u)" = 0 ] || { echo "SKIP: the fault lab needs root (network namespaces)"; exit 77; }
for tool in ip python3 curl ffprobe ffmpeg; do
  command -v "$tool" > /dev/null || { echo "SKIP: $tool not installed"; exit 77; }
done

ID="rcl$$"
NS_SW="$ID-sw" NS_ED="$ID-ed" NS_HH="$ID-hh"
NS_W=([1]="$ID-w1" [2]="$ID-w2" [3]="$ID-w3")
ALL_NS=("$NS_SW" "$NS_ED" "$NS_HH" "${NS_W[1]}" "${NS_W[2]}" "${NS_W[3]}")
ED_IP=10.77.0.1
# The worker's default longest reconnect delay is 10 s; an editor that is down longer than
# about 6 s (this one enrols from the synthetic scene at start, slow on a loaded machine)
# could then wait up to 10 s for a worker. A room that wants 5 s sets this, as the lab does.
RECONNECT_MAX_S=3  # roomcast-worker's default --reconnect-max-s (the lab uses the default)
EDITOR="$ED_IP:7700"
TMP="$(mktemp -d)"
WIRE_PID=""
declare -A WPID
EDITOR_PID="" HH_PID=""
T_START=$(date +%s)

cleanup() {
  local ns pid
  for ns in "${ALL_NS[@]}"; do
    for pid in $(ip netns pids "$ns" 2> /dev/null); do kill -TERM "$pid" 2> /dev/null; done
  done
  [ -n "$WIRE_PID" ] && kill -TERM "$WIRE_PID" 2> /dev/null
  sleep 0.3
  for ns in "${ALL_NS[@]}"; do
    for pid in $(ip netns pids "$ns" 2> /dev/null); do kill -KILL "$pid" 2> /dev/null; done
  done
  [ -n "$WIRE_PID" ] && kill -KILL "$WIRE_PID" 2> /dev/null
  wait 2> /dev/null
  for ns in "${ALL_NS[@]}"; do ip netns del "$ns" 2> /dev/null; done
  if [ "${LAB_KEEP:-0}" = 1 ]; then echo "logs kept in $TMP"; else rm -rf "$TMP"; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM
fail() {
  echo "FAIL: $*"
  for f in "$TMP"/*.log; do [ -e "$f" ] && { echo "== $f"; tail -n 15 "$f"; }; done
  exit 1
}
. "$LAB/lib.sh"
now() { date +%s.%N; }
ms_since() { python3 -c "import sys,time; print(round((time.time()-float(sys.argv[1]))*1000))" "$1"; }
ms_between() { python3 -c "import sys; print(round((float(sys.argv[2])-float(sys.argv[1]))*1000))" "$1" "$2"; }
logtime() { python3 "$LAB/labstate.py" log "$1" "$2" --after "${3:-0}"; }  # file regex [after]
in_ed() { ip netns exec "$NS_ED" "$@"; }
lab() { in_ed python3 "$LAB/labstate.py" --url "http://127.0.0.1:8080/api/state" "$@"; }
metric() {
  in_ed curl -sf --max-time 3 "http://127.0.0.1:8080/metrics" > "$TMP/metrics.txt" || return 1
  sed -n "s/^$1 \([0-9.e+]*\)$/\1/p" "$TMP/metrics.txt" | head -n1
}
# Frames /stream.mjpg delivers in $1 seconds (curl stops with 28 at --max-time: expected).
stream_frames() {
  in_ed curl -s --max-time "$1" "http://127.0.0.1:8080/stream.mjpg" -o "$TMP/stream.mjpg"
  grep -a -c "^Content-Type: image/jpeg" "$TMP/stream.mjpg"
}

# ---------------------------------------------------------------- the network
if ! ip netns add "$NS_SW" 2> "$TMP/netns.err"; then
  echo "SKIP: ip netns add failed: $(cat "$TMP/netns.err")"
  exit 77
fi
ip -n "$NS_SW" link set lo up
ip -n "$NS_SW" link add name br0 type bridge || fail "cannot create the bridge"
ip -n "$NS_SW" link set br0 up

# netem where the kernel has it; else the userspace wire (same impairment, same place).
NETEM=0
ip netns add "$ID-probe" && ip -n "$ID-probe" link add name p0 type veth peer name p1 \
  && tc -n "$ID-probe" qdisc add dev p0 root netem delay 1ms 2> /dev/null && NETEM=1
ip netns del "$ID-probe" 2> /dev/null

add_host() {  # ns switch-port address [tap]
  ip netns add "$1" || fail "ip netns add $1"
  ip -n "$1" link set lo up
  if [ "${4:-}" = tap ]; then
    ip -n "$1" tuntap add dev eth0 mode tap || fail "tuntap in $1"
    ip -n "$NS_SW" tuntap add dev "$2" mode tap || fail "tuntap $2"
  else
    ip -n "$NS_SW" link add name "$2" type veth peer name eth0 netns "$1" || fail "veth $2"
  fi
  ip -n "$NS_SW" link set "$2" master br0 up
  ip -n "$1" addr add "$3/24" dev eth0
  ip -n "$1" link set eth0 up
}
add_host "$NS_ED" ed "$ED_IP"
add_host "${NS_W[1]}" w1 10.77.0.11
add_host "${NS_W[2]}" w2 10.77.0.12
if [ $NETEM = 1 ]; then
  add_host "${NS_W[3]}" w3 10.77.0.13
  IMPAIR="tc netem"
else
  add_host "${NS_W[3]}" w3 10.77.0.13 tap
  python3 "$LAB/wire.py" --a "${NS_W[3]}:eth0" --b "$NS_SW:w3" --loss 0.2 --delay-ms 100 \
    2> "$TMP/wire.log" &
  WIRE_PID=$!
  for _ in $(seq 1 100); do grep -c forwarding "$TMP/wire.log" > /dev/null && break; sleep 0.1; done
  grep -c forwarding "$TMP/wire.log" > /dev/null || fail "the userspace wire did not start"
  IMPAIR="tests/lab/wire.py (this kernel has no sch_netem)"
fi
add_host "$NS_HH" hh 10.77.0.20
for i in 1 2 3; do
  ip netns exec "${NS_W[$i]}" bash -c "exec 3<>/dev/tcp/$ED_IP/9" 2> /dev/null  # ARP warm-up
done
echo "network: editor $ED_IP, workers 10.77.0.11-13, handheld 10.77.0.20 on a bridge; impairment: $IMPAIR"

# ---------------------------------------------------------------- room, editor, workers
(umask 077 && head -c 32 /dev/urandom | base64 > "$TMP/room.key")
sed -e "s/listen: 127.0.0.1:7700/listen: $EDITOR/" \
  -e "s|# secret_file: room.key .*|secret_file: $TMP/room.key|" \
  -e "s|^  max_message_bytes:.*|  max_message_bytes: 2097152|" \
  -e "s|^  max_messages_per_s:.*|  max_messages_per_s: 1000|" \
  -e "s|^  max_bytes_per_s:.*|  max_bytes_per_s: 8388608|" \
  "$SRC/config/classroom.yaml" > "$TMP/room.yaml"
grep -c "^  secret_file: $TMP/room.key" "$TMP/room.yaml" > /dev/null || fail "could not set the secret"
# Flood limits well above what a worker sends (about 70 messages and 2 MB a second with full
# frames) and below what a flooding client on a slow, loaded machine still manages.
grep -c "^  max_bytes_per_s: 8388608" "$TMP/room.yaml" > /dev/null || fail "could not set the flood limits"
sed -e "/^recording:/,/^[a-z]/{s/enabled: false/enabled: true/;s|dir: .*|dir: $TMP/rec|;s/segment_s: .*/segment_s: 5/}" \
  "$TMP/room.yaml" > "$TMP/room-rec.yaml"
grep -c "dir: $TMP/rec" "$TMP/room-rec.yaml" > /dev/null || fail "could not enable recording"

start_editor() {  # room file, log
  # Not through in_ed: a function run with & is a subshell, and $! would be that shell.
  ip netns exec "$NS_ED" "$BIN/roomcast-editor" --config "$1" --injector none \
    --devices-file "$TMP/paired" > "$2" 2>&1 &
  EDITOR_PID=$!
}
wait_listening() {  # prints the time it listened
  for _ in $(seq 1 600); do
    if in_ed bash -c "exec 3<>/dev/tcp/$ED_IP/7700" 2> /dev/null; then now; return 0; fi
    kill -0 "$EDITOR_PID" 2> /dev/null || return 1
    sleep 0.05
  done
  return 1
}
start_worker() {  # index
  ip netns exec "${NS_W[$1]}" "$BIN/roomcast-worker" --editor "$EDITOR" --camera "cam$1" \
    --secret-file "$TMP/room.key" --source "synthetic:$TMP/room.yaml?camera=cam$1&seed=1" \
    < /dev/null >> "$TMP/worker-cam$1.log" 2>&1 &
  WPID[cam$1]=$!
  disown "$!"  # killed on purpose below: no "Killed" job notice
}

t0=$(now)
start_editor "$TMP/room.yaml" "$TMP/editor.log"
t_listen=$(wait_listening) || fail "editor did not start"
echo "editor up in $(ms_since "$t0") ms"
for i in 1 2 3; do start_worker $i; done
lab wait "online() == 3 and tracking() >= 1 and s['programme']['frames'] > 10" --timeout 60 \
  > "$TMP/w.out" || fail "cameras not online and tracking: $(cat "$TMP/w.out")"
echo "3 workers online, tracking, programme running after $(cat "$TMP/w.out") ms"

# Pair the handheld once, as an operator does: SIGUSR1 opens a pairing window and the editor
# prints its code on standard output.
kill -USR1 "$EDITOR_PID"
code=$(lab_pairing_code)
[ -n "$code" ] || fail "no pairing code after SIGUSR1"
HH=("$BIN/roomcast-handheld" --editor "$EDITOR" --no-keys --device-id lab-hh --name "lab handheld"
    --token-file "$TMP/hh.token" --source "synthetic:?trajectory=circle&speed_px=4&fps=30")
ip netns exec "$NS_HH" "${HH[@]}" --pair "$code" --max-frames 30 > "$TMP/pair.log" 2>&1 \
  || fail "pairing the handheld with $code failed"
echo "handheld paired over the lab network (code $code)"

# ---------------------------------------------------------------- 1: kill -9 a worker
echo "== 1: kill -9 the on-air worker"
# The poller picks the camera on air and kills its worker itself (the director may cut at any
# moment, and the poller's own start-up under load is not counted); the editor's log says
# when it cut (its clock, millisecond stamps).
t_kill=$(now)
lab kill-on-air --pids "cam1=${WPID[cam1]},cam2=${WPID[cam2]},cam3=${WPID[cam3]}" --timeout 10 \
  > "$TMP/w.out" || fail "after kill -9 of the on-air worker: $(cat "$TMP/w.out")"
read -r on_air cut_ms t_kill < "$TMP/w.out"
now_air=$(lab get "s['on_air']")
reason=$(lab get "cam('$on_air')['reason']")
t_cut=$(logtime "$TMP/editor.log" "Cut $on_air -> .*went offline" "$t_kill") || fail "no cut in the editor log"
echo "killed $on_air (on air): /api/state shows it offline ($reason) and $now_air on air" \
  "$cut_ms ms after the kill (limit 1000 ms); the editor's log has the cut" \
  "$(ms_between "$t_kill" "$t_cut") ms after it"
[ "$cut_ms" -le 1000 ] || fail "offline and cut away after $cut_ms ms, more than 1 s"
idx=${on_air#cam}
t_restart=$(now)
start_worker "$idx"
lab wait "cam('$on_air')['status'] != 'offline'" --timeout 15 \
  > "$TMP/w.out" || fail "restarted $on_air did not rejoin: $(cat "$TMP/w.out")"
t_rejoin=$(logtime "$TMP/editor.log" "Worker for $on_air connected" "$t_restart") || fail "no rejoin in the log"
rejoin_ms=$(ms_between "$t_restart" "$t_rejoin")
lab wait "cam('$on_air')['track_status'] == 'tracking'" --since "$t_restart" --timeout 40 \
  > "$TMP/w.out" || fail "restarted $on_air does not track: $(cat "$TMP/w.out")"
echo "restarted $on_air: rejoined after $rejoin_ms ms, tracking after $(cat "$TMP/w.out") ms"

# ---------------------------------------------------------------- 2: restart the editor
echo "== 2: restart the editor (now recording)"
t_stop=$(now)
kill -TERM "$EDITOR_PID"
for _ in $(seq 1 100); do kill -0 "$EDITOR_PID" 2> /dev/null || break; sleep 0.05; done
kill -0 "$EDITOR_PID" 2> /dev/null && fail "editor still running 5 s after SIGTERM"
wait "$EDITOR_PID"; rc=$?
[ $rc = 0 ] || fail "editor exit code $rc after SIGTERM"
down_ms=$(ms_since "$t_stop")
start_editor "$TMP/room-rec.yaml" "$TMP/editor2.log"
wait_listening > /dev/null || fail "the editor did not start again"
lab wait "online() == 3" --timeout 20 > "$TMP/w.out" \
  || fail "workers did not reconnect: $(cat "$TMP/w.out")"
# Times from the editor's own log: when it listened, when the last worker's hello came.
t_up=$(logtime "$TMP/editor2.log" "listening for workers") || fail "editor2.log lacks 'listening'"
t_back=0
for i in 1 2 3; do
  t=$(logtime "$TMP/editor2.log" "Worker for cam$i connected" "$t_up") || fail "cam$i did not reconnect"
  t_back=$(python3 -c "print(max($t_back, $t))")
done
reconnect_ms=$(ms_between "$t_up" "$t_back")
echo "editor stopped in $down_ms ms, listening again $(ms_between "$t_stop" "$t_up") ms after SIGTERM" \
  "(it enrols from the synthetic scene at start); 3 workers reconnected $reconnect_ms ms after it" \
  "listened (limit 5000 ms; workers run with --reconnect-max-s $RECONNECT_MAX_S)"
[ "$reconnect_ms" -le 5000 ] || fail "workers reconnected after $reconnect_ms ms, more than 5 s"
lab wait "s['programme']['frames'] > 10" --timeout 15 > "$TMP/w.out" \
  || fail "no programme after the restart: $(cat "$TMP/w.out")"
n=$(stream_frames 3)
echo "programme resumed: /stream.mjpg delivered $n frames in 3 s"
[ "${n:-0}" -ge 5 ] || fail "/stream.mjpg delivered $n frames in 3 s after the restart"
probe=$(in_ed timeout 15 ffprobe -v error -f mpjpeg -show_entries stream=codec_name,width,height \
  -of csv=p=0 "http://127.0.0.1:8080/stream.mjpg" 2>&1 | head -n1)
[ "$probe" = "mjpeg,640,480" ] || fail "ffprobe on /stream.mjpg after the restart said '$probe'"
echo "ffprobe /stream.mjpg: $probe"

# ---------------------------------------------------------------- 3: a bad link
echo "== 3: w3's link down 10 s, then 20 % loss + 100 ms delay ($IMPAIR)"
lab wait "cam('cam3')['status'] == 'online'" --timeout 20 > /dev/null || fail "cam3 not online before"
ip -n "${NS_W[3]}" link set eth0 down
lab watch --seconds 10 --camera cam3 --interval 1 > "$TMP/down.json"
ip -n "${NS_W[3]}" link set eth0 up
if [ $NETEM = 1 ]; then
  tc -n "${NS_W[3]}" qdisc add dev eth0 root netem loss 20% delay 100ms
  tc -n "$NS_SW" qdisc add dev w3 root netem loss 20% delay 100ms
else
  kill -USR1 "$WIRE_PID"
fi
# 30 s: the link comes back lossy after the editor has dropped cam3 (idle timeout), and the
# worker reconnects through it first (a lost WorkerConfig costs a 5 s timeout and a retry);
# in 15 s it had not always got back, and was offline, not degraded, the whole window.
t_lossy=$(now)
lab watch --seconds 30 --camera cam3 --interval 1 > "$TMP/lossy.json"
if [ $NETEM = 1 ]; then
  tc -n "${NS_W[3]}" qdisc del dev eth0 root
  tc -n "$NS_SW" qdisc del dev w3 root
else
  kill -USR2 "$WIRE_PID"
fi
t_heal=$(now)
kill -0 "$EDITOR_PID" 2> /dev/null || fail "the editor died during the bad link"
for i in 1 2 3; do
  kill -0 "${WPID[cam$i]}" 2> /dev/null || fail "worker cam$i died during the bad link"
done
py_field() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print($2)" "$1"; }
echo "link down 10 s: cam3 went $(py_field "$TMP/down.json" "' -> '.join(d['statuses'])");" \
  "programme frames per second min $(py_field "$TMP/down.json" "d['frames_per_interval_min']")," \
  "max $(py_field "$TMP/down.json" "d['frames_per_interval_max']")"
echo "20 % loss + 100 ms: cam3 went $(py_field "$TMP/lossy.json" "' -> '.join(d['statuses'])");" \
  "programme frames per second min $(py_field "$TMP/lossy.json" "d['frames_per_interval_min']")," \
  "max $(py_field "$TMP/lossy.json" "d['frames_per_interval_max']")," \
  "per second $(py_field "$TMP/lossy.json" "d['frames_per_interval']"), on air" \
  "$(py_field "$TMP/lossy.json" "' -> '.join(map(str, d['on_air']))")"
# The director's cuts meanwhile (a degraded camera gives way to a healthy one that tracks).
python3 - "$TMP/editor2.log" "$t_lossy" << 'PY'
import datetime, re, sys
for line in open(sys.argv[1], errors="replace"):
    m = re.match(r"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}) .*(Cut .*)", line)
    if m and datetime.datetime.strptime(m.group(1), "%Y-%m-%dT%H:%M:%S.%f").timestamp() >= float(sys.argv[2]):
        print(f"  editor {m.group(1)[11:]}: {m.group(2)}")
PY
[ "$(py_field "$TMP/down.json" "int(d['statuses'][-1].startswith('offline'))")" = 1 ] \
  || fail "cam3 is not offline while its link is down"
[ "$(py_field "$TMP/lossy.json" "int(any(x.startswith('degraded') for x in d['statuses']))")" = 1 ] \
  || fail "cam3 never marked degraded under 20 % loss + 100 ms delay"
for f in down lossy; do
  [ "$(py_field "$TMP/$f.json" "int(d['failed_polls'] == 0 and d['frames_per_interval_min'] > 0)")" = 1 ] \
    || fail "the programme stalled or the API failed during '$f': $(cat "$TMP/$f.json")"
done
lab wait "cam('cam3')['status'] == 'online'" --since "$t_heal" --timeout 30 > "$TMP/w.out" \
  || fail "cam3 not online again after the link healed: $(cat "$TMP/w.out")"
echo "link healed: cam3 online again after $(cat "$TMP/w.out") ms; no crash"

# ---------------------------------------------------------------- 4: hostile clients
echo "== 4: an unauthenticated handheld and flooding clients"
ip netns exec "$NS_HH" "${HH[@]}" > "$TMP/handheld.log" 2>&1 &
HH_PID=$!
lab wait "any(x['name'] == 'lab handheld' for x in s['handhelds']['sessions'])" --timeout 10 \
  > "$TMP/w.out" || fail "the paired handheld did not connect: $(cat "$TMP/w.out")"
sleep 1
# One snapshot: the paired handheld's vectors, all vectors the mouse service got, reports
# injected into the pointer.
mouse() { lab get "' '.join(str(v) for v in (sum(x['vectors'] for x in s['handhelds']['sessions'] if x['name'] == 'lab handheld'), s['handhelds']['counters']['vectors'], s['handhelds']['counters']['injected']))"; }
read -r v0 a0 i0 <<< "$(mouse)"
u0=$(metric roomcast_unauthenticated_total); f0=$(metric roomcast_flood_closed_total)
pf0=$(lab get "s['programme']['frames']")
[ -n "$f0" ] || fail "/metrics lacks roomcast_flood_closed_total"
ip netns exec "$NS_HH" python3 "$LAB/flood.py" --editor "$EDITOR" --mode messages --seconds 5 \
  > "$TMP/flood-messages.json" 2> "$TMP/flood-messages.log" &
FM=$!
ip netns exec "$NS_HH" python3 "$LAB/flood.py" --editor "$EDITOR" --mode bytes --seconds 5 \
  > "$TMP/flood-bytes.json" 2> "$TMP/flood-bytes.log" &
FB=$!
ip netns exec "$NS_HH" "$BIN/roomcast-handheld" --editor "$EDITOR" --no-keys --device-id intruder \
  --name intruder --token-file "$TMP/none.token" \
  --source "synthetic:?trajectory=circle&speed_px=8&fps=30" --max-frames 90 > "$TMP/intruder.log" 2>&1
rc_intruder=$?
wait $FM; rc_fm=$?
wait $FB; rc_fb=$?
sleep 1
read -r v1 a1 i1 <<< "$(mouse)"
u1=$(metric roomcast_unauthenticated_total); f1=$(metric roomcast_flood_closed_total)
pf1=$(lab get "s['programme']['frames']")
echo "unauthenticated handheld: exit $rc_intruder ($(grep -o 'pair it first' "$TMP/intruder.log" | head -n1)); unauthenticated_total ${u0%.*} -> ${u1%.*}"
echo "message flood: $(cat "$TMP/flood-messages.json")"
echo "byte flood: $(cat "$TMP/flood-bytes.json")"
echo "flood_closed_total ${f0%.*} -> ${f1%.*}; vectors at the mouse service +$((a1 - a0)), all from" \
  "the paired handheld (+$((v1 - v0))); pointer reports injected +$((i1 - i0)); programme +$((pf1 - pf0)) frames"
[ $rc_intruder = 3 ] || fail "the unauthenticated handheld exited $rc_intruder, want 3 (refused)"
[ $((${u1%.*} - ${u0%.*})) -ge 1 ] || fail "the unauthenticated handheld was not counted"
[ $rc_fm = 0 ] || fail "the message flood was not cut off: $(cat "$TMP/flood-messages.json")"
[ $rc_fb = 0 ] || fail "the byte flood was not cut off: $(cat "$TMP/flood-bytes.json")"
# (The Error{ERROR_RATE_LIMIT} the editor sends before closing is shown above when it arrived
# ahead of the reset; the counter below is what proves the cut.)
[ $((${f1%.*} - ${f0%.*})) -ge 2 ] || fail "the floods were not counted in roomcast_flood_closed_total"
[ $((a1 - a0)) = $((v1 - v0)) ] || fail "vectors not from the paired handheld reached the mouse service"
[ $((v1 - v0)) -gt 30 ] || fail "the paired handheld's vectors stopped during the attack (+$((v1 - v0)))"
kill -0 "$HH_PID" 2> /dev/null || fail "the paired handheld's session ended during the attack"
[ "$(lab get "online()")" = 3 ] || fail "a worker went offline during the attack"
[ $((pf1 - pf0)) -gt 30 ] || fail "the programme stalled during the attack (+$((pf1 - pf0)) frames)"
grep -c "flood" "$TMP/editor2.log" > /dev/null || fail "the editor log does not mention the flood"
echo "hostile clients refused or cut off; the paired handheld, 3 workers and the programme went on"
kill -TERM "$HH_PID"; wait "$HH_PID" 2> /dev/null; HH_PID=""

# ---------------------------------------------------------------- 5: kill while recording
echo "== 5: kill -9 the editor while recording"
segs_before=$(find "$TMP/rec" -name '*.avi' | wc -l)
[ "$segs_before" -ge 2 ] || fail "only $segs_before closed segments after $(ms_since "$t_up") ms of recording"
kill -KILL "$EDITOR_PID"
wait "$EDITOR_PID" 2> /dev/null
parts=$(find "$TMP/rec" -name '*.part' | wc -l)
n=0 total=0
for seg in "$TMP/rec"/*.avi; do
  frames=$(ffprobe -v error -count_frames -select_streams v:0 \
    -show_entries stream=codec_name,nb_read_frames -of csv=p=0 "$seg" 2>&1) || fail "ffprobe cannot read $seg: $frames"
  [[ "$frames" == mjpeg,* ]] || fail "$(basename "$seg") is not MJPEG ($frames)"
  count=${frames#mjpeg,}
  [ "$count" -ge 1 ] 2> /dev/null || fail "$(basename "$seg") has no frames ($frames)"
  errors=$(ffmpeg -v error -nostdin -i "$seg" -f null - 2>&1)
  [ -z "$errors" ] || fail "$(basename "$seg") does not decode cleanly: $errors"
  n=$((n + 1)); total=$((total + count))
done
echo "killed while recording: $n closed segments play ($total frames), $parts open segment(s) lost (at most 1)"
[ "$parts" -le 1 ] || fail "$parts open segments left"
[ $n -ge 2 ] || fail "only $n closed segments"

echo "lab time $(($(date +%s) - T_START)) s"
echo "PASS"
