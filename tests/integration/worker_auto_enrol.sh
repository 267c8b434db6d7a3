#!/usr/bin/env bash
# roomcast-worker --auto-enrol (issue 7's live enrolment): a worker without target models
# enrols the person from its own camera and tracks with the models it built.
#  - Megamind.avi (Debian's opencv-doc, a face in every frame): the worker is idle until the
#    front model exists, writes it to the model file, then tracks on most later frames; the
#    file is a valid model file (roomcast-worker --model reads it back).
#  - vtest.avi (people too far away for a face): no model file, the worker stays idle.
#  - misuse: --auto-enrol with --model is one line on stderr and exit 2.
# Skips (77) when opencv-doc is not installed.
set -euo pipefail
BIN=${ROOMCAST_BIN_DIR:?}
DATA=/usr/share/doc/opencv-doc/examples/data
[ -f "$DATA/Megamind.avi" ] || { echo "SKIP: $DATA/Megamind.avi missing (opencv-doc)"; exit 77; }
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
W="$BIN/roomcast-worker"

"$W" --source "file:$DATA/Megamind.avi" --camera mm --no-editor --auto-enrol "$T/mm.yml" \
  --report-file "$T/mm.jsonl" --max-frames 150 2> "$T/mm.log"
grep -c "Enrolled view front on mm" "$T/mm.log" > /dev/null ||
  { echo "FAIL: no front view enrolled"; cat "$T/mm.log"; exit 1; }
grep -c "Tracking on mm with .* from automatic enrolment" "$T/mm.log" > /dev/null ||
  { echo "FAIL: tracking did not start with the enrolled models"; cat "$T/mm.log"; exit 1; }
grep -c "view: front" "$T/mm.yml" > /dev/null || { echo "FAIL: no front model in the file"; exit 1; }
[ ! -e "$T/mm.yml.tmp" ] || { echo "FAIL: temporary model file left behind"; exit 1; }
lines=$(wc -l < "$T/mm.jsonl")
[ "$lines" -eq 150 ] || { echo "FAIL: $lines report lines, not 150"; exit 1; }
# Frames before the front model are idle; after it, the tracker must hold the face.
first_active=$(awk '!/"status":"idle"/ { print NR; exit }' "$T/mm.jsonl")
[ -n "$first_active" ] || { echo "FAIL: never left idle"; exit 1; }
after=$((lines - first_active + 1))
tracking=$(tail -n "$after" "$T/mm.jsonl" | grep -c '"status":"tracking"' || true)
echo "front model at report $first_active; tracking on $tracking of the $after frames after it"
[ $((tracking * 10)) -ge $((after * 8)) ] || { echo "FAIL: tracking on fewer than 80 % of them"; exit 1; }
# The file is usable as it is.
"$W" --source "file:$DATA/Megamind.avi" --no-editor --model "$T/mm.yml" --max-frames 5 \
  --report-file "$T/again.jsonl" 2> "$T/again.log" ||
  { echo "FAIL: the enrolled file does not load"; cat "$T/again.log"; exit 1; }

"$W" --source "file:$DATA/vtest.avi" --camera vt --no-editor --auto-enrol "$T/vt.yml" \
  --report-file "$T/vt.jsonl" --max-frames 40 2> "$T/vt.log"
[ ! -e "$T/vt.yml" ] || { echo "FAIL: enrolled a model without a face"; exit 1; }
[ "$(grep -c '"status":"idle"' "$T/vt.jsonl")" -eq 40 ] || { echo "FAIL: vtest not idle"; exit 1; }

set +e
"$W" --source "file:$DATA/Megamind.avi" --no-editor --auto-enrol "$T/x.yml" --model "$T/mm.yml" \
  > /dev/null 2> "$T/err"
rc=$?
set -e
[ $rc -eq 2 ] || { echo "FAIL: --auto-enrol with --model gave exit $rc, not 2"; exit 1; }
grep -c "excludes --model" "$T/err" > /dev/null || { echo "FAIL: no message"; cat "$T/err"; exit 1; }
echo "PASS: worker enrolled $(grep -c 'view:' "$T/mm.yml") view(s) live from Megamind.avi"
