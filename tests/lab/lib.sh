# Helpers the lab's loopback scenarios share; source it after setting SRC (the source tree)
# and TMP (the scenario's scratch folder), and defining fail().

# lab_room_file P1 P2 [SED_ARGS...]: a room key in $TMP/room.key and $TMP/room.yaml, the
# example classroom with the editor on 127.0.0.1:P1, HTTP on 127.0.0.1:P2, that key as the
# room secret, and the extra sed arguments applied.
lab_room_file() {
  local p1=$1 p2=$2
  shift 2
  (umask 077 && head -c 32 /dev/urandom | base64 > "$TMP/room.key")
  sed -e "s/listen: 127.0.0.1:7700/listen: 127.0.0.1:$p1/" -e "s/http: 127.0.0.1:8080/http: 127.0.0.1:$p2/" \
    -e "s|# secret_file: room.key .*|secret_file: $TMP/room.key|" "$@" \
    "$SRC/config/classroom.yaml" > "$TMP/room.yaml"
  grep -q "^  secret_file: $TMP/room.key" "$TMP/room.yaml" || fail "could not set the room secret"
}

# lab_wait_http URL PID: until URL/api/state answers (30 s at most); fails when PID exits.
lab_wait_http() {
  for _ in $(seq 1 300); do
    curl -sf --max-time 1 "$1/api/state" -o /dev/null && return 0
    kill -0 "$2" 2> /dev/null || fail "editor exited at start"
    sleep 0.1
  done
  fail "the editor did not answer on $1 within 30 s"
}

# lab_pairing_code [N]: the Nth pairing code (default: the last) the editor printed on its
# standard output ($TMP/editor.log), waiting up to 5 s for it; empty when there is none.
lab_pairing_code() {
  local c=""
  for _ in $(seq 1 50); do
    c=$(sed -n 's/^pairing code \([0-9]\{6\}\) valid .*/\1/p' "$TMP/editor.log" | sed -n "${1:-\$}p")
    [ -n "$c" ] && break
    sleep 0.1
  done
  echo "$c"
}
