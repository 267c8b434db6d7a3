#!/usr/bin/env bash
# A man in the middle between a worker and the editor (proto/roomcast.proto, "Authentication":
# the channel binding). The relay terminates TLS towards the worker with a certificate of its
# own (the worker was tricked into pinning it) and opens its own TLS session to the editor,
# then relays every byte of the handshake: with TLS the proofs cover each session's exported
# keying material, so the worker refuses the editor's proof and the camera never goes online,
# while a worker connecting directly does. The same relay over plain TCP succeeds: plain TCP
# stays relayable, as documented (use TLS off a trusted LAN).
set -uo pipefail
. "$(dirname "$0")/lib.sh"
require_programs roomcast-editor roomcast-worker
require_tools curl python3 openssl

P3=$((P2 + 1))
(umask 077 && head -c 32 /dev/urandom | base64 >"$TMP/room.key")
mkdir -p "$TMP/tls" "$TMP/mitm"
openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 2 \
  -subj /CN=127.0.0.1 -keyout "$TMP/mitm/key.pem" -out "$TMP/mitm/cert.pem" >/dev/null 2>&1 ||
  fail "openssl could not make the relay's certificate"
MITM_FP=$(openssl x509 -in "$TMP/mitm/cert.pem" -noout -fingerprint -sha256 | sed 's/.*=//; s/://g' | tr A-F a-f)

# relay MODE: listens on P3 and relays every connection to the editor on P1 (MODE tls: TLS
# terminated on both sides with the relay's own certificate; plain: bytes as they are).
relay() {
  python3 - "$1" "$P3" "$P1" "$TMP/mitm/cert.pem" "$TMP/mitm/key.pem" <<'PY' >"$TMP/relay-$1.log" 2>&1 &
import socket, ssl, sys, threading
mode, listen, target, cert, key = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], sys.argv[5]
server_ctx = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
server_ctx.load_cert_chain(cert, key)
client_ctx = ssl.SSLContext(ssl.PROTOCOL_TLS_CLIENT)
client_ctx.check_hostname = False
client_ctx.verify_mode = ssl.CERT_NONE
def pump(a, b, what):
    n = 0
    try:
        while True:
            d = a.recv(65536)
            if not d:
                break
            b.sendall(d)
            n += len(d)
    except OSError:
        pass
    print(f"{what}: {n} bytes relayed", flush=True)
    for s in (a, b):
        try:
            s.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
def serve(c):
    try:
        up = socket.create_connection(("127.0.0.1", target))
        if mode == "tls":
            c = server_ctx.wrap_socket(c, server_side=True)
            up = client_ctx.wrap_socket(up)
        print("relaying a connection", flush=True)
        threading.Thread(target=pump, args=(c, up, "client->editor"), daemon=True).start()
        pump(up, c, "editor->client")
    except (OSError, ssl.SSLError) as e:
        print(f"relay failed: {e}", flush=True)
ls = socket.socket()
ls.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
ls.bind(("127.0.0.1", listen))
ls.listen(8)
print("listening", flush=True)
while True:
    c, _ = ls.accept()
    threading.Thread(target=serve, args=(c,), daemon=True).start()
PY
  RELAY_PID=$!
  pids+=($RELAY_PID)
  for _ in $(seq 1 50); do grep -q listening "$TMP/relay-$1.log" 2>/dev/null && return; sleep 0.1; done
  fail "the relay did not start"
}
# status CURL... : cam1's status in /api/state.
status() { "$@" "$HTTP/api/state" | jq_py "[c['status'] for c in s['cameras'] if c['id']=='$CAM'][0]"; }
# online_within S CURL...: 0 when CAM leaves offline within S seconds.
online_within() {
  local n=$(($1 * 5)); shift
  for _ in $(seq 1 $n); do
    st=$(status "$@" 2>/dev/null)
    [ -n "$st" ] && [ "$st" != offline ] && return 0
    sleep 0.2
  done
  return 1
}
worker() { # worker NAME CAMERA PORT ARG...: a synthetic worker in the background
  local name=$1 cam=$2 port=$3; shift 3
  "$BIN/roomcast-worker" --editor 127.0.0.1:$port --camera $cam --secret-file "$TMP/room.key" "$@" \
    --source "synthetic:$TMP/room.yaml?camera=$cam&seed=1" </dev/null >"$TMP/$name.log" 2>&1 &
  pids+=($!)
}

# ---- TLS: the relayed handshake is refused by both sides.
make_room -e "s|# secret_file: room.key .*|secret_file: $TMP/room.key|" \
  -e "s|^  listen: 127.0.0.1:$P1.*|  listen: 127.0.0.1:$P1\n  tls: {cert_file: $TMP/tls/editor.crt, key_file: $TMP/tls/editor.key}|"
grep -q "^  secret_file: $TMP/room.key" "$TMP/room.yaml" || fail "could not set editor.secret_file"
start_editor
FP=$(sed -n 's/.*SHA-256 fingerprint \([0-9a-f]\{64\}\).*/\1/p' "$TMP/editor.log" | head -n 1)
[ ${#FP} -eq 64 ] || fail "no fingerprint line in the editor's log"
HTTP="https://127.0.0.1:$P2"
CURL=(curl -sf --max-time 5 --cacert "$TMP/tls/editor.crt")
relay tls
CAM=cam1
worker relayed-tls cam1 $P3 --tls-fingerprint "$MITM_FP"
online_within 8 "${CURL[@]}" && fail "the relayed TLS worker went online: the handshake was relayed"
grep -q "relaying a connection" "$TMP/relay-tls.log" || fail "the worker never went through the relay"
line=$(grep -m1 "did not prove the room secret on this TLS session" "$TMP/relayed-tls.log")
[ -n "$line" ] || fail "the relayed worker does not say the editor's proof failed on its TLS session"
echo "relay between two TLS sessions refused by the worker: ${line#*] }"
failures=$("${CURL[@]}" "$HTTP/api/state" | jq_py "s['auth']['failures']")
[ "$failures" -ge 1 ] || fail "the editor counted no authentication failure for the relay ($failures)"
echo "the editor counted $failures failed authentications (the relayed worker left at its proof)"
# The same worker connecting directly (pinning the editor) goes online: the set-up is sound.
CAM=cam2
worker direct-tls cam2 $P1 --tls-fingerprint "$FP"
online_within 15 "${CURL[@]}" || fail "a direct TLS worker did not go online"
echo "a direct TLS worker (cam2) went online"
kill -TERM $RELAY_PID 2>/dev/null
stop_editor

# ---- Plain TCP: the same relay succeeds (the documented limit).
make_room -e "s|# secret_file: room.key .*|secret_file: $TMP/room.key|" -e "s/^  http: 127.0.0.1:$P2.*/  http: 127.0.0.1:$P2/"
start_editor
HTTP="http://127.0.0.1:$P2"
CURL=(curl -sf --max-time 5)
relay plain
CAM=cam1
worker relayed-plain cam1 $P3
online_within 15 "${CURL[@]}" || fail "the plain relay did not carry the worker's session"
grep -q "relaying a connection" "$TMP/relay-plain.log" || fail "the plain worker never went through the relay"
echo "plain TCP: the relayed worker (cam1) went online - plain TCP is relayable, as documented"
echo "PASS"
