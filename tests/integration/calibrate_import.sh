#!/usr/bin/env bash
# roomcast-calibrate import on Pose2Sim's real 4-camera calibration (Calib_scene.toml): the
# written camera files must project the treadmill points to the pixels listed in
# ../shared/data/multicam/SOURCE.md (which were checked by drawing them on the frames), and
# the N-view triangulation of those pixels must give the points back. Skips (77) when the
# shared data is absent (a user's clone has no ../shared).
set -euo pipefail
BIN="${ROOMCAST_BIN_DIR:?}/roomcast-calibrate"
TOML="${ROOMCAST_SHARED_DIR:-/nonexistent}/data/multicam/pose2sim_demo_singleperson/calibration/Calib_scene.toml"
[[ -f "$TOML" ]] || { echo "SKIP: $TOML absent"; exit 77; }
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$BIN" --log-level warn import --toml "$TOML" --out-dir "$OUT" > "$OUT/written.txt"
for c in cam01 cam02 cam03 cam04; do
  grep -q "$OUT/$c.yml" "$OUT/written.txt" || fail "no $c.yml written"
  grep -q '^camera_matrix: !!opencv-matrix' "$OUT/$c.yml" || fail "$c.yml is not an OpenCV camera file"
done

# SOURCE.md, "Projection test", the Calib_scene.toml ("scene") columns, rounded to pixels:
# point x y z | cam01 u v | cam02 u v | cam03 u v | cam04 u v
cat > "$OUT/expected.txt" <<'TABLE'
-2.0 0.3 0   326 962  717 1000  829 1493  383 1617
-2.0 0 0     225 969  617 997   917 1404  539 1603
-2.0 -0.3 0  116 976  520 995   993 1326  709 1588
0 0.3 0      830 1440 624 1369  127 1135  627 1001
0 0 0        712 1480 469 1359  224 1089  731 976
0 -0.3 0     579 1525 319 1349  312 1047  841 949
TABLE
worst=0
points=()
while read -r x y z _; do points+=(--point "$x,$y,$z"); done < "$OUT/expected.txt"
# One run per camera projects all six points: "x y z u v" per line, in table order.
for i in 1 2 3 4; do
  "$BIN" --log-level warn project --camera "$OUT/cam0$i.yml" "${points[@]}" > "$OUT/proj$i.txt"
done
row=0
while read -r x y z u1 v1 u2 v2 u3 v3 u4 v4; do
  row=$((row + 1))
  exp=("$u1 $v1" "$u2 $v2" "$u3 $v3" "$u4 $v4")
  args=()
  for i in 1 2 3 4; do
    read -r _ _ _ gu gv < <(sed -n "${row}p" "$OUT/proj$i.txt")
    read -r eu ev <<< "${exp[$((i - 1))]}"
    [[ -n "$gu" && "$gu" != behind ]] || fail "point ($x, $y, $z) does not project into cam0$i"
    err=$(awk -v a="$gu" -v b="$gv" -v c="$eu" -v d="$ev" 'BEGIN { printf "%.3f", sqrt((a-c)^2 + (b-d)^2) }')
    echo "point ($x, $y, $z) cam0$i: projected $gu $gv, SOURCE.md $eu $ev, error $err px"
    awk -v e="$err" 'BEGIN { exit !(e < 1.5) }' || fail "reprojection error $err px >= 1.5 px"
    worst=$(awk -v a="$worst" -v b="$err" 'BEGIN { print (b > a ? b : a) }')
    args+=(--camera "$OUT/cam0$i.yml" --pixel "$eu,$ev")
  done
  # Triangulating the four listed (rounded) pixels gives the point back to within 1 cm.
  read -r tx ty tz _ _ rms _ <<< "$("$BIN" --log-level warn triangulate "${args[@]}")"
  d=$(awk -v a="$tx" -v b="$ty" -v c="$tz" -v x="$x" -v y="$y" -v z="$z" \
    'BEGIN { printf "%.4f", sqrt((a-x)^2 + (b-y)^2 + (c-z)^2) }')
  echo "point ($x, $y, $z): triangulated ($tx, $ty, $tz), off by $d m, reprojection RMS $rms px"
  awk -v e="$d" 'BEGIN { exit !(e < 0.01) }' || fail "triangulation off by $d m"
done < "$OUT/expected.txt"

# A broken file: one clear line, exit 2.
printf '[int_cam01_img]\nmatrix = [ [ 1.0, 0.0 ] ]\n' > "$OUT/bad.toml"
rc=0
"$BIN" import --toml "$OUT/bad.toml" --out-dir "$OUT/bad" > "$OUT/bad.txt" 2>&1 || rc=$?
[[ $rc == 2 ]] || { cat "$OUT/bad.txt"; fail "bad TOML exited $rc, expected 2"; }
grep -q 'int_cam01_img' "$OUT/bad.txt" || { cat "$OUT/bad.txt"; fail "message does not name the table"; }
echo "PASS: worst reprojection error $worst px over 6 points x 4 cameras"
