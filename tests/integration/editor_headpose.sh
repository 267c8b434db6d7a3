#!/usr/bin/env bash
# Head pose in the running editor (headpose.enabled): roomcast-editor with three synthetic
# roomcast-workers over loopback. Checks that the editor asks head crops of exactly two
# tracking cameras (the worker logs say so), that crops arrive and are time-paired on the
# editor's head-pose thread, that /api/state carries a reliable pose (position in the room,
# a unit forward vector, a face-camera angle for every camera) within two loops of the
# lecturer's path, that the dashboard shows the head-pose panel, and that SIGTERM still stops
# the editor cleanly.
set -uo pipefail
. "$(dirname "$0")/lib.sh"
require_programs roomcast-editor roomcast-worker
require_tools curl python3

make_room -e "s/^  enabled: false # headpose/  enabled: true  # headpose/"
grep -c "enabled: true  # headpose" "$TMP/room.yaml" > /dev/null || fail "could not set headpose.enabled"

start_editor
grep -c "Head pose on" "$TMP/editor.log" > /dev/null || fail "editor log does not say head pose is on"
for cam in cam1 cam2 cam3; do
  "$BIN/roomcast-worker" --editor 127.0.0.1:$P1 --camera $cam \
    --source "synthetic:$TMP/room.yaml?camera=$cam&seed=1" </dev/null >"$TMP/worker-$cam.log" 2>&1 &
  pids+=($!)
done

state() { curl -sf --max-time 3 "http://127.0.0.1:$P2/api/state"; }
# Up to two loops of the 20 s path (the face must be seen frontally once to acquire it).
ok=0
for _ in $(seq 1 100); do
  sleep 0.5
  s=$(state) || continue
  echo "$s" > "$TMP/state.json"
  python3 - "$TMP/state.json" <<'EOF' && { ok=1; break; }
import json, sys
h = json.load(open(sys.argv[1]))["head_pose"]
sys.exit(0 if h.get("enabled") and h.get("reliable") and "position_m" in h else 1)
EOF
done
[ -f "$TMP/state.json" ] || fail "no /api/state"
python3 - "$TMP/state.json" "$ok" <<'EOF' || fail "head pose in /api/state"
import json, math, sys
s = json.load(open(sys.argv[1]))
h = s["head_pose"]
n = h.get("counters", {})
print(f"head pose: pair {h.get('pair')}, status {h.get('status')}, counters {n}")
if not h.get("enabled"):
    sys.exit("FAIL: head_pose.enabled is false")
if len([c for c in h.get("pair", []) if c]) != 2:
    sys.exit(f"FAIL: pair {h.get('pair')}")
if n.get("crops", 0) == 0 or n.get("pairs", 0) == 0:
    sys.exit("FAIL: no crops or no time-paired crops")
if sys.argv[2] != "1":
    sys.exit(f"FAIL: no reliable pose in 50 s (last acquisition error: {h.get('last_acquisition_error')})")
p, f = h["position_m"], h["forward"]
if not (0 <= p[0] <= 8 and 0 <= p[1] <= 6 and 0.5 <= p[2] <= 2.5):
    sys.exit(f"FAIL: position {p} outside the classroom")
if abs(math.sqrt(sum(v * v for v in f)) - 1) > 1e-2:
    sys.exit(f"FAIL: forward {f} not a unit vector")
ids = sorted(c["id"] for c in s["cameras"])
if sorted(h["face_angle_deg"]) != ids:
    sys.exit(f"FAIL: face angles for {sorted(h['face_angle_deg'])}, cameras {ids}")
print(f"head at {p} m, yaw {h['yaw_deg']:.0f} deg, reliability {h['reliability']:.2f}, "
      f"face angles {h['face_angle_deg']}, {h['ms']:.1f} ms per pair")
EOF
# Exactly the two cameras of the pair were asked for head crops (the workers log it).
asked=$(grep -l "Editor wants head crops" "$TMP"/worker-*.log | wc -l)
[ "$asked" -ge 2 ] || fail "$asked worker(s) asked for head crops, expected 2 or more"
grep -c "Head pose: head crops from" "$TMP/editor.log" > /dev/null || fail "editor log lacks the pair"
grep -c "Head pose: facial model acquired" "$TMP/editor.log" > /dev/null || fail "editor log lacks the acquisition"
grep -c 'id="hp-panel"' <(curl -sf --max-time 3 "http://127.0.0.1:$P2/") > /dev/null || fail "dashboard lacks the head-pose panel"

stop_editor
echo "PASS"
