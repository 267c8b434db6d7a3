#!/usr/bin/env bash
# roomcast-eval room on real footage: Pose2Sim's single-person capture (four calibrated
# portrait cameras, ../shared/data/multicam), the room file written by
# tests/eval/pose2sim_room.sh, the person enrolled from one head ellipse of cam01's frame 0.
# Checks what the command promises, not how well today's tracker does: the calibration rule
# took cam01/cam02 (1080 wide against 1088) as centred crops and refused nothing, every
# camera reported every frame, the figures are fractions and durations within their ranges
# and add up (the overall counts are the cameras' sums), the status time-line covers each
# video, and a calibration grossly different from its video and a malformed label file are
# refused with a message naming the file. With the hand labels (tests/eval/labels, or
# ROOMCAST_ROOM_LABELS) the labelled figures are checked too. Skips (77) when the shared data is absent (a user's clone has no ../shared).
set -euo pipefail
BIN="${ROOMCAST_BIN_DIR:?}"
SRC="${ROOMCAST_SOURCE_DIR:?}"
DATA="${ROOMCAST_SHARED_DIR:-/nonexistent}/data/multicam/pose2sim_demo_singleperson"
[[ -f "$DATA/calibration/Calib_scene.toml" && -f "$DATA/videos/cam01.mp4" ]] ||
  { echo "SKIP: $DATA absent"; exit 77; }
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

ROOMCAST_BIN_DIR="$BIN" "$SRC/tests/eval/pose2sim_room.sh" "$DATA" "$TMP/room" \
  --enrol cam01 0 487,395,48,62 > /dev/null
VIDEOS=()
for c in cam01 cam02 cam03 cam04; do VIDEOS+=("$c=$DATA/videos/$c.mp4"); done

LABELS="${ROOMCAST_ROOM_LABELS:-$SRC/tests/eval/labels/pose2sim_demo_singleperson.json}"
LABEL_ARGS=()
[[ -f "$LABELS" ]] && LABEL_ARGS=(--labels "$LABELS")
"$BIN/roomcast-eval" room --config "$TMP/room/room.yaml" --videos "${VIDEOS[@]}" \
  "${LABEL_ARGS[@]}" --json > "$TMP/out.json" 2> "$TMP/err.txt" || { cat "$TMP/err.txt"; fail "roomcast-eval room failed"; }

python3 - "$TMP/out.json" <<'EOF'
import json, math, sys
j = json.load(open(sys.argv[1]))
fail = lambda m: sys.exit("FAIL: " + m)
cams = j["cameras"]
if sorted(cams) != ["cam01", "cam02", "cam03", "cam04"]:
    fail(f"cameras {sorted(cams)}")
if j["pacing"] != "lockstep" or j["lockstep_stalls"] != 0:
    fail(f"pacing {j['pacing']} with {j['lockstep_stalls']} stalls")
if j["rejected_values"] != 0:
    fail(f"the editor rejected {j['rejected_values']} values")
frac = lambda x: isinstance(x, (int, float)) and 0.0 <= x <= 1.0
for cid, c in sorted(cams.items()):
    note = c["calibration"]
    if cid in ("cam01", "cam02"):
        if "centred crop" not in note or "(-4.0, -0.0)" not in note:
            fail(f"{cid}: calibration note {note!r}")
    elif note != "fits":
        fail(f"{cid}: calibration note {note!r}")
    if c["frames"] != 100 or c["reports"] != 100:
        fail(f"{cid}: {c['reports']} reports of {c['frames']} frames")
    tl = c["status_timeline"]
    if tl[0]["from"] != 0 or tl[-1]["to"] != 99 or any(
            a["to"] + 1 != b["from"] for a, b in zip(tl, tl[1:])):
        fail(f"{cid}: time-line {tl}")
    if any(r["status"] == "none" for r in tl):
        fail(f"{cid}: frames without a report: {tl}")
    if not frac(c["tracking_fraction_all_frames"]) or c["static_lock_s"] < 0:
        fail(f"{cid}: {c}")
    line = " ".join(f"{r['status']} {r['from']}-{r['to']}" for r in tl)
    print(f"{cid}: {note}; {line}")
o = j["overall"]
if "labelled_frames" in o:
    total = 0
    for cid, c in sorted(cams.items()):
        for k in ("tracking_on_target", "false_tracking_fraction"):
            if not frac(c[k]):
                fail(f"{cid}: {k} = {c[k]}")
        if not (0 <= c["longest_false_lock_s"] <= c["false_tracking_s"] <= 100 / 60 + 1e-9):
            fail(f"{cid}: false tracking {c['false_tracking_s']} s, longest {c['longest_false_lock_s']} s")
        total += c["labelled_frames"]
        print(f"{cid}: on target {c['tracking_on_target']:.2f}, false {c['false_tracking_s']:.2f} s, "
              f"longest {c['longest_false_lock_s']:.2f} s, re-acquire {c['reacquire_frames_median']}, "
              f"hints {c['hints_sent']}")
    if o["labelled_frames"] != total:
        fail(f"overall labelled frames {o['labelled_frames']} != {total}")
    if not frac(o["tracking_on_target"]) or not frac(o["programme_shows_target"]):
        fail(f"overall {o}")
    if o["hints_sent"] != sum(c["hints_sent"] for c in cams.values()):
        fail("hints do not add up")
    print(f"overall: on target {o['tracking_on_target']:.2f}, programme shows the target "
          f"{o['programme_shows_target']:.2f} of {o['programme_scored_frames']} frames")
print("PASS")
EOF

# A calibration twice the video's size is refused before anything runs, naming both files.
sed -e 's/^image_width: .*/image_width: 2176/' -e 's/^image_height: .*/image_height: 3840/' \
  "$TMP/room/calib/cam03.yml" > "$TMP/room/calib/cam03-big.yml"
sed 's|calib/cam03.yml|calib/cam03-big.yml|' "$TMP/room/room.yaml" > "$TMP/room/big.yaml"
if "$BIN/roomcast-eval" room --config "$TMP/room/big.yaml" --videos "${VIDEOS[@]}" \
    > /dev/null 2> "$TMP/big.txt"; then
  fail "a calibration of 2176x3840 for a 1088x1920 video was accepted"
fi
grep -q "cam03-big.yml is 2176x3840 but video $DATA/videos/cam03.mp4 is 1088x1920" "$TMP/big.txt" ||
  { cat "$TMP/big.txt"; fail "the refusal does not name the camera's files and sizes"; }

# A label without its half axes: refused, naming the file and the key.
cat > "$TMP/bad.json" <<'EOF'
{"clip": "x", "cameras": {"cam01": {"width": 1080, "height": 1920,
  "frames": [{"frame": 0, "visible": true, "x": 480, "y": 390, "hx": 43}]}}}
EOF
if "$BIN/roomcast-eval" room --config "$TMP/room/room.yaml" --videos "${VIDEOS[@]}" \
    --labels "$TMP/bad.json" > /dev/null 2> "$TMP/bad.txt"; then
  fail "a label without hy was accepted"
fi
grep -q "bad.json.*cameras.cam01.frames\[0\].hy: required key is missing" "$TMP/bad.txt" ||
  { cat "$TMP/bad.txt"; fail "the label error does not name the file and key"; }
echo "PASS: roomcast-eval room on the Pose2Sim single-person capture"
