#!/usr/bin/env bash
# What TLS costs, in one run on this machine: two roomcast-editors on loopback (plain, and
# editor.tls with HTTP left plain so only the workers' channel differs), one synthetic worker
# each (cam1, same seed) with its full frames asked for by a viewer of /cameras/cam1/stream.mjpg
# (the heaviest uplink: the camera on air), for DURATION seconds side by side. Prints each
# worker's network (uplink) thread CPU and whole-process CPU from --stats-file, each editor's
# process CPU (ingest; both serve the same viewer), bytes received, and the TLS/plain ratios.
# Usage: ROOMCAST_BIN_DIR=build/release/bin tests/eval/tls_cost.sh [DURATION_S]
set -uo pipefail
BIN="${ROOMCAST_BIN_DIR:?}"
SRC="${ROOMCAST_SOURCE_DIR:-$(cd "$(dirname "$0")/../.." && pwd)}"
D="${1:-20}"
TMP="$(mktemp -d)"
pids=()
trap 'for p in "${pids[@]}"; do kill -TERM $p 2>/dev/null; done; sleep 1; rm -rf "$TMP"' EXIT
cpu_s() { awk -v t="$(getconf CLK_TCK)" '{print ($14 + $15) / t}' "/proc/$1/stat"; }
B=$((20000 + RANDOM % 20000))
for mode in plain tls; do
  [ $mode = plain ] && P=$B || P=$((B + 2))
  extra=""
  [ $mode = tls ] && extra="\n  tls: {cert_file: $TMP/tls.crt, key_file: $TMP/tls.key, http: false}"
  sed -e "s|^  listen: 127.0.0.1:7700.*|  listen: 127.0.0.1:$P$extra|" -e "s/http: 127.0.0.1:8080/http: 127.0.0.1:$((P + 1))/" \
    "$SRC/config/classroom.yaml" >"$TMP/$mode.yaml"
  "$BIN/roomcast-editor" --config "$TMP/$mode.yaml" --injector none --devices-file "$TMP/$mode.paired" \
    >"$TMP/editor-$mode.log" 2>&1 &
  pids+=($!); eval "EPID_$mode=$!"
done
for _ in $(seq 1 300); do
  (exec 3<>/dev/tcp/127.0.0.1/$((B + 2))) 2>/dev/null && (exec 3<>/dev/tcp/127.0.0.1/$B) 2>/dev/null && break
  sleep 0.1
done
FP=$(sed -n 's/.*SHA-256 fingerprint \([0-9a-f]\{64\}\).*/\1/p' "$TMP/editor-tls.log" | head -n 1)
[ -n "$FP" ] || { echo "no fingerprint"; cat "$TMP/editor-tls.log"; exit 1; }
for mode in plain tls; do
  [ $mode = plain ] && P=$B || P=$((B + 2))
  args=()
  [ $mode = tls ] && args=(--tls-fingerprint "$FP")
  "$BIN/roomcast-worker" --editor 127.0.0.1:$P --camera cam1 "${args[@]}" --duration-s "$D" \
    --source "synthetic:$TMP/$mode.yaml?camera=cam1&seed=1" --stats-file "$TMP/worker-$mode.json" \
    --log-level warn </dev/null >"$TMP/worker-$mode.log" 2>&1 &
  pids+=($!); eval "WPID_$mode=$!"
done
sleep 2
for mode in plain tls; do
  [ $mode = plain ] && P=$B || P=$((B + 2))
  curl -s --max-time $((D - 3)) "http://127.0.0.1:$((P + 1))/cameras/cam1/stream.mjpg" -o /dev/null &
  pids+=($!)
done
e0p=$(cpu_s $EPID_plain); e0t=$(cpu_s $EPID_tls)
wait $WPID_plain $WPID_tls
e1p=$(cpu_s $EPID_plain); e1t=$(cpu_s $EPID_tls)
for mode in plain tls; do
  [ $mode = plain ] && P=$B || P=$((B + 2))
  curl -s "http://127.0.0.1:$((P + 1))/metrics" | sed -n 's/^roomcast_ingress_bytes_total \(.*\)/\1/p' >"$TMP/bytes-$mode"
done
python3 - "$TMP" "$D" "$e0p" "$e1p" "$e0t" "$e1t" <<'PY'
import json, sys
tmp, d = sys.argv[1], float(sys.argv[2])
e = {"plain": float(sys.argv[4]) - float(sys.argv[3]), "tls": float(sys.argv[6]) - float(sys.argv[5])}
r = {}
for m in ("plain", "tls"):
    s = json.load(open(f"{tmp}/worker-{m}.json"))
    c = s["cpu"]
    b = open(f"{tmp}/bytes-{m}").read().strip() or "0"
    r[m] = (c["network_thread_s"], c["process_s"], e[m], float(b))
    print(f"{m:5s}: worker uplink thread {c['network_thread_s']:.2f} s, worker process {c['process_s']:.2f} s, "
          f"editor process {e[m]:.2f} s (while workers ran), editor ingress {float(b)/1e6:.1f} MB in {d:.0f} s")
p, t = r["plain"], r["tls"]
print(f"TLS/plain: uplink thread x{t[0]/p[0]:.2f}, worker process x{t[1]/p[1]:.3f}, editor process x{t[2]/p[2]:.3f}, "
      f"ingress bytes x{t[3]/max(p[3],1):.3f}")
PY
