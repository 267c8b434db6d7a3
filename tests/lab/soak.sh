#!/usr/bin/env bash
# Soak: the whole demo over loopback for a given time — roomcast-editor, three synthetic
# workers, a paired synthetic handheld, viewers attached to /stream.mjpg (long-lived ones,
# a camera viewer and one that reconnects every few seconds) and a dashboard-like poller of
# /api/state — while the resident memory (VmRSS, /proc/PID/status) and the open file
# descriptors (/proc/PID/fd) of the editor and of every worker are sampled.
#
#   soak.sh [--duration-s 600] [--warmup-s 60] [--interval-s 5] [--viewers 4]
#           [--max-rss-growth-mb 5] [--csv FILE]
#
# Prints, per process, RSS at the end of the warm-up, at the end, its maximum and the growth
# after the warm-up, and the fd counts (after warm-up, at the end, min, max), then checks
# RSS growth <= --max-rss-growth-mb and no fd growth (the fewest descriptors in the last third
# of the samples above the most in the first third; exit 1 otherwise). The samples go to
# --csv (time_s,process,rss_kb,fds). Environment: ROOMCAST_BIN_DIR, ROOMCAST_SOURCE_DIR;
# ROOMCAST_SOAK_S overrides --duration-s' default (CTest runs a short version).
set -uo pipefail
usage() { sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'; }
DURATION="${ROOMCAST_SOAK_S:-600}" WARMUP="" INTERVAL=5 VIEWERS=4 MAX_RSS_MB=5 CSV=""
while [ $# -gt 0 ]; do
  case "$1" in
    --duration-s) DURATION="$2"; shift 2 ;;
    --warmup-s) WARMUP="$2"; shift 2 ;;
    --interval-s) INTERVAL="$2"; shift 2 ;;
    --viewers) VIEWERS="$2"; shift 2 ;;
    --max-rss-growth-mb) MAX_RSS_MB="$2"; shift 2 ;;
    --csv) CSV="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "soak.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
for v in "$DURATION" "$INTERVAL" "$VIEWERS"; do
  [[ "$v" =~ ^[0-9]+$ ]] && [ "$v" -gt 0 ] || { echo "soak.sh: '$v' is not a positive whole number" >&2; exit 2; }
done
[ -n "$WARMUP" ] || WARMUP=$(( DURATION >= 240 ? 60 : DURATION / 3 ))
[ "$WARMUP" -lt "$DURATION" ] || { echo "soak.sh: --warmup-s must be below --duration-s" >&2; exit 2; }
BIN="${ROOMCAST_BIN_DIR:?set ROOMCAST_BIN_DIR to the bin folder of a build}"
SRC="${ROOMCAST_SOURCE_DIR:?set ROOMCAST_SOURCE_DIR to the source tree}"
for p in roomcast-editor roomcast-worker roomcast-handheld; do
  [ -x "$BIN/$p" ] || { echo "SKIP: $p not built"; exit 77; }
done
for tool in curl python3; do
  command -v "$tool" > /dev/null || { echo "SKIP: $tool not installed"; exit 77; }
done

TMP="$(mktemp -d)"
[ -n "$CSV" ] || CSV="$TMP/samples.csv"
pids=() viewer_pids=()
cleanup() {
  for pid in "${viewer_pids[@]}" "${pids[@]}"; do kill -TERM "$pid" 2> /dev/null; done
  sleep 0.5
  for pid in "${viewer_pids[@]}" "${pids[@]}"; do kill -KILL "$pid" 2> /dev/null; done
  wait 2> /dev/null
  rm -rf "$TMP"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
fail() { echo "FAIL: $*"; for f in "$TMP"/*.log; do echo "== $f"; tail -n 10 "$f"; done; exit 1; }

P1=$((20000 + RANDOM % 20000)); P2=$((P1 + 1))
. "$SRC/tests/lab/lib.sh"
lab_room_file "$P1" "$P2"
URL="http://127.0.0.1:$P2"
"$BIN/roomcast-editor" --config "$TMP/room.yaml" --injector none --devices-file "$TMP/paired" \
  --pair-window --log-level warn > "$TMP/editor.log" 2>&1 &
EDITOR_PID=$!
pids+=($EDITOR_PID)
lab_wait_http "$URL" "$EDITOR_PID"
declare -A PROC=([editor]=$EDITOR_PID)
for cam in cam1 cam2 cam3; do
  "$BIN/roomcast-worker" --editor "127.0.0.1:$P1" --camera $cam --secret-file "$TMP/room.key" \
    --source "synthetic:$TMP/room.yaml?camera=$cam&seed=1" --log-level warn \
    < /dev/null > "$TMP/worker-$cam.log" 2>&1 &
  PROC[worker-$cam]=$!
  pids+=($!)
done
state() { curl -sf --max-time 3 "$URL/api/state"; }
py() { python3 -c "import json,sys; s=json.load(sys.stdin); print($1)"; }
# --pair-window opened a pairing window; its code is on the editor's standard output.
code=$(lab_pairing_code 1)
[ -n "$code" ] || fail "no pairing code on the editor's standard output"
HH=("$BIN/roomcast-handheld" --editor "127.0.0.1:$P1" --no-keys --device-id soak-hh --name soak
    --token-file "$TMP/hh.token" --source "synthetic:?trajectory=circle&speed_px=4&fps=30" --log-level warn)
"${HH[@]}" --pair "$code" --max-frames 10 > "$TMP/pair.log" 2>&1 || fail "pairing the handheld failed"
"${HH[@]}" > "$TMP/handheld.log" 2>&1 &
pids+=($!)

# Viewers: long-lived programme viewers, one camera viewer, one that reconnects every 5 s,
# and a dashboard-like poller (state every second, metrics and a thumbnail every 5 s).
for i in $(seq 1 "$VIEWERS"); do
  curl -s --max-time $((DURATION + 30)) "$URL/stream.mjpg" -o /dev/null &
  viewer_pids+=($!)
done
curl -s --max-time $((DURATION + 30)) "$URL/cameras/cam2/stream.mjpg" -o /dev/null &
viewer_pids+=($!)
( while :; do curl -s --max-time 5 "$URL/stream.mjpg" -o /dev/null; done ) &
viewer_pids+=($!)
( i=0; while :; do
    curl -s --max-time 2 "$URL/api/state" -o /dev/null
    if [ $((i % 5)) = 0 ]; then
      curl -s --max-time 2 "$URL/metrics" -o /dev/null
      curl -s --max-time 2 "$URL/cameras/cam1/thumbnail.jpg" -o /dev/null
    fi
    i=$((i + 1)); sleep 1
  done ) &
viewer_pids+=($!)

echo "soak: editor, 3 workers, a paired handheld, $VIEWERS+2 viewers, a poller for ${DURATION} s" \
  "(warm-up ${WARMUP} s, a sample every ${INTERVAL} s)"
echo "time_s,process,rss_kb,fds" > "$CSV"
t0=$(date +%s)
next=0
while :; do
  t=$(( $(date +%s) - t0 ))
  [ $t -gt "$DURATION" ] && break
  if [ $t -ge $next ]; then
    for name in "${!PROC[@]}"; do
      pid=${PROC[$name]}
      [ -d /proc/$pid ] || fail "$name (pid $pid) died after $t s"
      rss=$(awk '/^VmRSS:/ {print $2}' /proc/$pid/status)
      fds=$(ls /proc/$pid/fd | wc -l)
      echo "$t,$name,$rss,$fds" >> "$CSV"
    done
    next=$((next + INTERVAL))
  fi
  sleep 1
done
frames=$(state | py "s['programme']['frames']") || fail "the editor's API does not answer at the end"
online=$(state | py "sum(1 for c in s['cameras'] if c['status'] != 'offline')")
viewers=$(state | py "s.get('viewers', {})")
echo "at the end: programme frames $frames, cameras online $online, viewers $viewers"

python3 - "$CSV" "$WARMUP" "$MAX_RSS_MB" << 'EOF'
import csv, sys
path, warmup, max_mb = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
rows = {}
for r in csv.DictReader(open(path)):
    rows.setdefault(r["process"], []).append((int(r["time_s"]), int(r["rss_kb"]), int(r["fds"])))
ok = True
print(f"{'process':14} {'rss@warmup':>11} {'rss@end':>9} {'rss max':>9} {'growth':>9}   "
      f"{'fds@warmup':>10} {'fds@end':>7} {'min':>4} {'max':>4}")
for name in sorted(rows):
    s = rows[name]
    after = [x for x in s if x[0] >= warmup]
    if len(after) < 2:
        print(f"{name}: too few samples after the warm-up"); ok = False; continue
    w, e = after[0], after[-1]
    growth_mb = (e[1] - w[1]) / 1024
    fds = [x[2] for x in after]
    print(f"{name:14} {w[1]/1024:9.1f}MB {e[1]/1024:7.1f}MB {max(x[1] for x in after)/1024:7.1f}MB "
          f"{growth_mb:+7.2f}MB   {w[2]:10d} {e[2]:7d} {min(fds):4d} {max(fds):4d}")
    if growth_mb > max_mb:
        print(f"  {name}: RSS grew {growth_mb:.2f} MB after the warm-up (limit {max_mb:g} MB)"); ok = False
    # Short-lived viewers and the poller hold a descriptor or two at any sampling moment, so
    # one sample against another says nothing; a leak shows as the fewest descriptors of the
    # last third of the samples exceeding the most of the first third.
    third = max(1, len(fds) // 3)
    if min(fds[-third:]) > max(fds[:third]):
        print(f"  {name}: open file descriptors grew from {min(fds[:third])}-{max(fds[:third])} "
              f"to {min(fds[-third:])}-{max(fds[-third:])}"); ok = False
sys.exit(0 if ok else 1)
EOF
rc=$?
[ $rc = 0 ] || fail "memory or file descriptors grew (samples in $CSV)"
echo "PASS"
