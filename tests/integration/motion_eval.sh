#!/usr/bin/env bash
# The motion engine's accuracy goals on real images (Debian opencv-doc samples):
# lossless == 1, integer_recovered >= 0.99, rotation_rms_deg <= 1 (rotations up to 5 deg).
set -euo pipefail
data=/usr/share/doc/opencv-doc/examples/data
eval_bin="${ROOMCAST_BIN_DIR:?}/roomcast-eval"
imgs=()
for f in basketball1.png rubberwhale1.png graf1.png aero1.jpg; do
  [[ -f "$data/$f" ]] && imgs+=("$data/$f")
done
if [[ ${#imgs[@]} -eq 0 ]]; then
  echo "SKIP: opencv-doc sample images not installed" >&2
  exit 77
fi
out=$("$eval_bin" motion --image "${imgs[@]}" --shifts 25 --blocks 10 --json)
echo "$out"
python3 - "$out" <<'PY'
import json, sys
r = json.loads(sys.argv[1])
ok = True
def check(name, cond):
    global ok
    print(("ok   " if cond else "FAIL ") + name + " = " + str(r[name.split()[0]]))
    ok &= cond
check("lossless", r["lossless"] == 1.0)
check("integer_recovered", r["integer_recovered"] >= 0.99)
check("subpixel_rms_px", r["subpixel_rms_px"] <= 0.25)
check("rotation_rms_deg", r["rotation_rms_deg"] <= 1.0)
check("rotation_valid", r["rotation_valid"] >= 0.99)
sys.exit(0 if ok else 1)
PY
