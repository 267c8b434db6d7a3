#!/usr/bin/env bash
# roomcast-handheld as a user runs it: --help, misuse exits 2 with one line, and a synthetic
# run with no editor listening keeps measuring (vectors dumped as JSON lines, compared with
# the synthetic ground truth) while it retries the connection.
set -euo pipefail
bin="${ROOMCAST_BIN_DIR:?}/roomcast-handheld"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$bin" --help | grep -c -- "--source" > /dev/null
set +e
"$bin" --editor nowhere --source synthetic: 2>"$tmp/err1"; rc1=$?
"$bin" --editor 127.0.0.1:7 --source bogus:x --no-keys 2>"$tmp/err2"; rc2=$?
set -e
[[ $rc1 -eq 2 ]] || { echo "bad --editor: exit $rc1, want 2"; exit 1; }
grep -q "HOST:PORT" "$tmp/err1"
[[ $rc2 -eq 2 ]] || { echo "bad --source: exit $rc2, want 2"; cat "$tmp/err2"; exit 1; }

# Port 9 on loopback: nothing listens (discard service absent); the handheld retries quietly.
"$bin" --editor 127.0.0.1:9 --no-keys --max-frames 45 --dump-vectors "$tmp/v.jsonl" \
  --source "synthetic:?trajectory=circle&speed_px=6&radius_px=50&fps=60" 2>"$tmp/log"
grep -q "unreachable" "$tmp/log"
python3 - "$tmp/v.jsonl" <<'PY'
import json, math, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
assert len(rows) == 45, len(rows)
moving = [r for r in rows if r["valid"] and "true_dx" in r]
assert len(moving) >= 43, len(moving)
err = [math.hypot(r["dx"] - r["true_dx"], r["dy"] - r["true_dy"]) for r in moving]
rms = math.sqrt(sum(e * e for e in err) / len(err))
print(f"vectors {len(moving)}, rms error vs truth {rms:.3f} px, max {max(err):.3f} px")
assert rms < 0.3 and max(err) < 1.0
assert all(not r["sent"] for r in rows)
PY
echo "handheld_cli: ok"
