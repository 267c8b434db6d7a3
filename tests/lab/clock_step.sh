#!/usr/bin/env bash
# Clock step: the editor's wall clock steps back 60 s (what an NTP step after a wrong time
# looks like) while three synthetic workers stream over loopback. Only the editor sees it:
# libfaketime (Debian's faketime package) is preloaded into the editor process alone, its
# offset read from a control file (FAKETIME_TIMESTAMP_FILE, re-read at every call), and
# CLOCK_MONOTONIC is left real (FAKETIME_DONT_FAKE_MONOTONIC=1), as with a real step. The
# machine's own clock is never touched.
#
#   clock_step.sh [--step-s -60] [--watch-s 20]
#
# Checks that no healthy worker is closed or reconnects (the editor's flood budgets and
# handshake timeouts run on the monotonic clock), that no camera goes offline, that every
# worker stamps its reports in the editor's new time within 10 s (its ClockSync follows a
# step at the next clock round, every 3 s) and that every camera's reports are accepted at
# the end of --watch-s. Prints the step seen in /api/state, the reports rejected meanwhile, the
# longest gap in each camera's accepted reports and the time until the workers stamp in the
# editor's new time.
# Exit 77 without libfaketime. About 40 s. Environment: ROOMCAST_BIN_DIR, ROOMCAST_SOURCE_DIR.
set -uo pipefail
STEP=-60 WATCH=20
while [ $# -gt 0 ]; do
  case "$1" in
    --step-s) STEP="$2"; shift 2 ;;
    --watch-s) WATCH="$2"; shift 2 ;;
    -h|--help) sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "clock_step.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[[ "$STEP" =~ ^[-+]?[0-9]+$ ]] || { echo "clock_step.sh: --step-s '$STEP' is not a whole number" >&2; exit 2; }
[[ "$WATCH" =~ ^[0-9]+$ ]] && [ "$WATCH" -gt 0 ] || { echo "clock_step.sh: --watch-s '$WATCH' is not a positive whole number" >&2; exit 2; }
BIN="${ROOMCAST_BIN_DIR:?set ROOMCAST_BIN_DIR to the bin folder of a build}"
SRC="${ROOMCAST_SOURCE_DIR:?set ROOMCAST_SOURCE_DIR to the source tree}"
for p in roomcast-editor roomcast-worker; do
  [ -x "$BIN/$p" ] || { echo "SKIP: $p not built"; exit 77; }
done
for tool in curl python3; do
  command -v "$tool" > /dev/null || { echo "SKIP: $tool not installed"; exit 77; }
done
FAKETIME_LIB=""
for f in /usr/lib/x86_64-linux-gnu/faketime/libfaketimeMT.so.1 /usr/lib/*/faketime/libfaketimeMT.so.1 \
         /usr/local/lib/faketime/libfaketimeMT.so.1; do
  [ -r "$f" ] && { FAKETIME_LIB="$f"; break; }
done
[ -n "$FAKETIME_LIB" ] || { echo "SKIP: libfaketime missing (apt-get install faketime)"; exit 77; }

TMP="$(mktemp -d)"
pids=()
cleanup() {
  local pid alive
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2> /dev/null; done
  for _ in $(seq 1 30); do
    alive=0
    for pid in "${pids[@]}"; do kill -0 "$pid" 2> /dev/null && alive=1; done
    [ $alive = 0 ] && break
    sleep 0.1
  done
  for pid in "${pids[@]}"; do kill -KILL "$pid" 2> /dev/null; done
  wait 2> /dev/null
  rm -rf "$TMP"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
fail() { echo "FAIL: $*"; for f in "$TMP"/*.log; do echo "== $f"; tail -n 10 "$f"; done; exit 1; }

P1=$((20000 + RANDOM % 20000)); P2=$((P1 + 1))
. "$SRC/tests/lab/lib.sh"
lab_room_file "$P1" "$P2"
echo "+0" > "$TMP/faketime"
LD_PRELOAD="$FAKETIME_LIB" FAKETIME_TIMESTAMP_FILE="$TMP/faketime" FAKETIME_NO_CACHE=1 \
  FAKETIME_DONT_FAKE_MONOTONIC=1 \
  "$BIN/roomcast-editor" --config "$TMP/room.yaml" --injector none > "$TMP/editor.log" 2>&1 &
EDITOR_PID=$!
pids+=($EDITOR_PID)
for _ in $(seq 1 300); do
  (exec 3<> /dev/tcp/127.0.0.1/$P1) 2> /dev/null && break
  kill -0 $EDITOR_PID 2> /dev/null || fail "editor exited at start"
  sleep 0.1
done
for cam in cam1 cam2 cam3; do
  "$BIN/roomcast-worker" --editor 127.0.0.1:$P1 --camera $cam --secret-file "$TMP/room.key" \
    --source "synthetic:$TMP/room.yaml?camera=$cam&seed=1" < /dev/null > "$TMP/worker-$cam.log" 2>&1 &
  pids+=($!)
done

# One Python process polls /api/state: waits for the cameras, steps the clock, watches.
python3 - "$P2" "$TMP/faketime" "$STEP" "$WATCH" "$TMP/editor.log" << 'PY' || fail "see above"
import json, sys, time, urllib.request
port, control, step, watch, editor_log = int(sys.argv[1]), sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
cams = ["cam1", "cam2", "cam3"]
def state():
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/state", timeout=5) as r:
        return json.load(r)
def by_id(s):
    return {c["id"]: c for c in s["cameras"]}
def counters(s):
    c = s["ingest"]
    out = {k: c.get(k, 0) for k in ("flood_closed", "protocol_errors")}
    out["connects"] = sum(cam["counters"]["connects"] for cam in s["cameras"])
    out["reports_rejected"] = sum(cam["counters"]["rejected"] for cam in s["cameras"])
    return out
deadline = time.monotonic() + 30
while True:
    try:
        s = state()
        if all(by_id(s).get(c, {}).get("status") not in (None, "offline") and by_id(s)[c].get("seq") is not None for c in cams):
            break
    except OSError:
        pass
    if time.monotonic() > deadline:
        print("FAIL: the three cameras did not come online within 30 s"); sys.exit(1)
    time.sleep(0.2)
time.sleep(3)  # a few clock rounds
before = state()
t_wall0, t_mono0 = before["time_us"], time.monotonic()
with open(control, "w") as f:
    f.write(f"{step:+d}\n")
step_mono = time.monotonic()
last_seq = {c: by_id(before)[c]["seq"] for c in cams}
last_change = {c: step_mono for c in cams}
longest_gap = {c: 0.0 for c in cams}
offline_samples, samples, seen_step, resynced_s = 0, 0, None, 0.0
while time.monotonic() - step_mono < watch:
    time.sleep(0.2)
    s = state()
    now = time.monotonic()
    if seen_step is None:
        seen_step = (s["time_us"] - t_wall0) / 1e6 - (now - t_mono0)
    samples += 1
    # The arrival delay (median of the last 30 reports) is near zero while the workers stamp
    # their reports with the editor's clock; the last sample off by a second or more says when
    # the last of them followed the step.
    if any(abs(by_id(s)[c].get("delay_ms", 0)) >= 1000 for c in cams):
        resynced_s = now - step_mono
    for c in cams:
        cam = by_id(s)[c]
        if cam["status"] == "offline":
            offline_samples += 1
        if cam.get("seq") != last_seq[c]:
            longest_gap[c] = max(longest_gap[c], now - last_change[c])
            last_seq[c], last_change[c] = cam.get("seq"), now
after = state()
for c in cams:
    longest_gap[c] = max(longest_gap[c], time.monotonic() - last_change[c])
cb, ca = counters(before), counters(after)
log = open(editor_log).read()
closed_lines = [l for l in log.splitlines() if "Closing connection" in l or "Refused connection" in l]
print(f"wall-clock step seen by the editor: {seen_step:+.1f} s (asked {step:+d} s; monotonic clock real)")
print(f"workers reconnected after the step: {ca['connects'] - cb['connects']}; editor close/refuse lines: {len(closed_lines)}")
print("counters (before -> after): " + ", ".join(f"{k} {cb[k]} -> {ca[k]}" for k in cb))
print(f"camera samples offline during {watch} s: {offline_samples} of {samples * len(cams)}")
print(f"workers stamping in the editor's new time {resynced_s:.1f} s after the step" + (" (or later: still off at the end)" if resynced_s > watch - 1 else ""))
print("longest gap in accepted reports per camera: " + ", ".join(f"{c} {longest_gap[c]:.1f} s" for c in cams))
ok = True
if ca["connects"] != cb["connects"] or closed_lines:
    print("FAIL: a healthy worker was closed or reconnected:", closed_lines[:3]); ok = False
for k in ("flood_closed", "protocol_errors"):
    if ca[k] != cb[k]:
        print(f"FAIL: {k} grew across the step"); ok = False
if offline_samples:
    print("FAIL: a camera went offline across the step"); ok = False
if any(time.monotonic() - last_change[c] > 2.0 for c in cams):
    print("FAIL: reports are still refused at the end of the watch:", {c: round(time.monotonic() - last_change[c], 1) for c in cams}); ok = False
if resynced_s > 10:
    print("FAIL: the workers' reports were not stamped in the editor's new time within 10 s"); ok = False
sys.exit(0 if ok else 1)
PY
for cam in cam1 cam2 cam3; do
  grep -q "Lost editor" "$TMP/worker-$cam.log" && fail "worker $cam lost the editor across the step"
done
echo "PASS"
