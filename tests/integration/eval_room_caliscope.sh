#!/usr/bin/env bash
# roomcast-eval room on caliscope's charuco_calibration session (four calibrated webcams around
# a desk, 1280x720 at 6 fps, a clone of https://github.com/mprib/caliscope named by
# ROOMCAST_CALISCOPE_DIR), the room file written by tests/eval/caliscope_room.sh from its
# camera_array.toml, scored against the hand labels in tests/eval/labels. Checks what the
# command promises, not how well today's tracker does: every camera's calibration fits its
# video, every camera reported every frame, the figures are fractions and durations within
# their ranges and add up, and the centre error of locks on the head is within onTarget's 1.5
# half axes. Skips (77) without the clone (a user's checkout has none).
set -euo pipefail
BIN="${ROOMCAST_BIN_DIR:?}"
SRC="${ROOMCAST_SOURCE_DIR:?}"
SESSION="${ROOMCAST_CALISCOPE_DIR:-/nonexistent}/tests/sessions/charuco_calibration"
[[ -f "$SESSION/camera_array.toml" && -f "$SESSION/calibration/extrinsic/cam_0.mp4" ]] ||
  { echo "SKIP: $SESSION absent (set ROOMCAST_CALISCOPE_DIR to a clone of mprib/caliscope)"; exit 77; }
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

ROOMCAST_BIN_DIR="$BIN" "$SRC/tests/eval/caliscope_room.sh" "$SESSION" "$TMP/room" --run \
  --labels "$SRC/tests/eval/labels/caliscope_charuco_calibration.json" --enrol cam_2@0 --json \
  > "$TMP/out.txt" 2> "$TMP/err.txt" || { cat "$TMP/err.txt"; fail "caliscope_room.sh --run failed"; }
tail -n 1 "$TMP/out.txt" > "$TMP/out.json"

python3 - "$TMP/out.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
fail = lambda m: sys.exit("FAIL: " + m)
cams = j["cameras"]
if sorted(cams) != ["cam_0", "cam_1", "cam_2", "cam_3"]:
    fail(f"cameras {sorted(cams)}")
if j["pacing"] != "lockstep" or j["lockstep_stalls"] != 0 or j["rejected_values"] != 0:
    fail(f"pacing {j['pacing']}, {j['lockstep_stalls']} stalls, {j['rejected_values']} rejected")
frac = lambda x: isinstance(x, (int, float)) and 0.0 <= x <= 1.0
total = 0
for cid, c in sorted(cams.items()):
    if c["calibration"] != "fits":
        fail(f"{cid}: calibration note {c['calibration']!r}")
    if c["frames"] != 111 or c["reports"] != 111 or c["labelled_frames"] != 111:
        fail(f"{cid}: {c['reports']} reports, {c['labelled_frames']} labels of {c['frames']} frames")
    for k in ("tracking_on_target", "false_tracking_fraction"):
        if not frac(c[k]):
            fail(f"{cid}: {k} = {c[k]}")
    if not (0 <= c["longest_false_lock_s"] <= c["false_tracking_s"] <= 111 / 6 + 1e-9):
        fail(f"{cid}: false tracking {c['false_tracking_s']} s, longest {c['longest_false_lock_s']} s")
    e50, e90 = c["on_target_centre_error_p50"], c["on_target_centre_error_p90"]
    if c["tracking_on_target"] > 0 and not (0 <= e50 <= e90 <= 1.5):
        fail(f"{cid}: centre error {e50} / {e90}")
    total += c["labelled_frames"]
    print(f"{cid}: on target {c['tracking_on_target']:.2f} (centre {e50:.2f} / {e90:.2f} half axes), "
          f"false {c['false_tracking_s']:.2f} s, longest {c['longest_false_lock_s']:.2f} s, "
          f"static {c['static_lock_s']:.2f} s, hints {c['hints_sent']}")
o = j["overall"]
if o["labelled_frames"] != total or not frac(o["tracking_on_target"]) or not frac(o["programme_shows_target"]):
    fail(f"overall {o}")
if o["hints_sent"] != sum(c["hints_sent"] for c in cams.values()):
    fail("hints do not add up")
print(f"overall: on target {o['tracking_on_target']:.2f}, programme shows the target "
      f"{o['programme_shows_target']:.2f} of {o['programme_scored_frames']} frames")
PY
echo "PASS: roomcast-eval room on caliscope's charuco_calibration session"
