#!/usr/bin/env bash
# The real-footage figure of issue 5: four real calibrated videos (the Pose2Sim demo in
# ../shared/data/multicam), the calibration imported with roomcast-calibrate import, the
# person enrolled from one view (cam01, frame 0, the head with its cyan cap) with
# roomcast-enroll, one standalone worker per video, and how far each camera's tracked head
# lies from the epipolar lines of the others (median px). The videos are not guaranteed to
# be synchronous and the calibration is good to ~10-35 px, so the figure is printed, not
# judged; the test checks that every camera tracked and a figure came out. Skips (77) when
# the shared data is absent (a user's clone has no ../shared).
set -euo pipefail
BIN="${ROOMCAST_BIN_DIR:?}"
SRC="${ROOMCAST_SOURCE_DIR:?}"
DATA="${ROOMCAST_SHARED_DIR:-/nonexistent}/data/multicam/pose2sim_demo_singleperson"
[[ -f "$DATA/calibration/Calib_scene.toml" && -f "$DATA/videos/cam01.mp4" ]] ||
  { echo "SKIP: $DATA absent"; exit 77; }
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$BIN/roomcast-calibrate" --log-level warn import --toml "$DATA/calibration/Calib_scene.toml" \
  --out-dir "$TMP/calib" > /dev/null
# The head in cam01's first frame (1080x1920): cap and pixelated face, looked up by eye.
"$BIN/roomcast-enroll" --log-level warn --video "$DATA/videos/cam01.mp4" --frame 0 \
  --ellipse 487,395,48,62 --view front --config "$SRC/config/classroom.yaml" -o "$TMP/person.yml"
"$BIN/roomcast-eval" epipolar --multicam "$DATA" --calibrations "$TMP/calib" \
  --models "$TMP/person.yml" --config "$SRC/config/classroom.yaml" --max-offset 3 --json \
  > "$TMP/out.json"
python3 - "$TMP/out.json" <<'EOF'
import json, math, sys
j = json.load(open(sys.argv[1]))
cams = j["cameras"]
if sorted(cams) != ["cam01", "cam02", "cam03", "cam04"]:
    sys.exit(f"FAIL: cameras {sorted(cams)}")
for cid, c in sorted(cams.items()):
    print(f"{cid}: tracking {c['tracking_fraction']:.2f} of {c['frames']} frames, head hy "
          f"{c['head_hy_px_median']:.0f} px, {c['pairs']} pairs, epipolar median "
          f"{c['epipolar_px_median']:.1f} px, p90 {c['epipolar_px_p90']:.1f} px")
    if c["frames"] < 90:
        sys.exit(f"FAIL: {cid} processed {c['frames']} frames of 100")
    if c["pairs"] == 0:
        sys.exit(f"FAIL: {cid} never tracked together with another camera")
m = j["epipolar_px_median"]
if not math.isfinite(m) or m < 0:
    sys.exit(f"FAIL: median {m}")
print("by frame offset:", [(o["offset_frames"], round(o["median_px"], 1)) for o in j.get("epipolar_px_median_by_offset", [])])
print(f"PASS: median distance from the other cameras' epipolar lines {m:.1f} px over {j['pairs']} pairs")
EOF
