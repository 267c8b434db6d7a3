#!/usr/bin/env bash
# Deployment as an administrator meets it: `cmake --install` of the build CTest runs in, into a
# DESTDIR staging dir with prefix /usr (what the .deb holds), must contain every program that
# was built, the systemd units (naming /usr/bin programs and /etc/roomcast settings), the
# sysusers/udev/modules-load files, the example configuration and the docs. The units pass
# `systemd-analyze verify` (pointed at the staged programs, since verify checks that ExecStart
# is executable) when systemd-analyze exists; without it that part is skipped, and with no
# build tree at all the whole test is skipped (77). Every option the units and the example
# env files pass must be one the program's --help lists.
set -euo pipefail
bin_dir="${ROOMCAST_BIN_DIR:?}"
build_dir="$(cd "$bin_dir/.." && pwd)"
[[ -f "$build_dir/CMakeCache.txt" && -f "$build_dir/cmake_install.cmake" ]] ||
  { echo "deploy_units: no CMake build tree at $build_dir, skipped"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
stage="$tmp/stage"
fail() { echo "deploy_units: FAIL: $*"; exit 1; }

DESTDIR="$stage" cmake --install "$build_dir" --prefix /usr >"$tmp/install.log" 2>&1 ||
  { tail -20 "$tmp/install.log"; fail "cmake --install into DESTDIR failed"; }

# Programs: every one of these that the build produced is installed; the two the units run
# must exist.
installed=0
for p in roomcast-scene roomcast-calibrate roomcast-worker roomcast-editor roomcast-enroll \
         roomcast-handheld roomcast-eval; do
  if [[ -x "$bin_dir/$p" ]]; then
    [[ -x "$stage/usr/bin/$p" ]] || fail "$p is built but not installed (no install(TARGETS) rule?)"
    installed=$((installed + 1))
  fi
done
for p in roomcast-worker roomcast-editor; do
  [[ -x "$stage/usr/bin/$p" ]] || fail "$p (run by the systemd units) is not installed"
done

units="$stage/usr/lib/systemd/system"
for f in "$units/roomcast-editor.service" "$units/roomcast-worker@.service" \
         "$stage/usr/lib/sysusers.d/roomcast.conf" \
         "$stage/usr/lib/udev/rules.d/60-roomcast-uinput.rules" \
         "$stage/usr/lib/modules-load.d/roomcast.conf" \
         "$stage/etc/roomcast/room.yaml.example" "$stage/etc/roomcast/worker-cam1.env.example" \
         "$stage/etc/roomcast/editor.env.example" \
         "$stage/usr/share/doc/roomcast/README.md" "$stage/usr/share/doc/roomcast/deploy.md" \
         "$stage/usr/share/doc/roomcast/LICENSE" "$stage/usr/share/doc/roomcast/copyright"; do
  [[ -s "$f" ]] || fail "missing after install: ${f#"$stage"}"
done
cmp -s "$stage/etc/roomcast/room.yaml.example" "${ROOMCAST_SOURCE_DIR:?}/config/classroom.yaml" ||
  fail "/etc/roomcast/room.yaml.example differs from config/classroom.yaml"
[[ ! -e "$stage/etc/roomcast/room.yaml" ]] || fail "install must not ship a live room.yaml"

# The installed units name the prefix's programs and /etc/roomcast (prefix /usr -> /etc).
grep -q '^ExecStart=/usr/bin/roomcast-editor --config \${ROOM_CONFIG}' "$units/roomcast-editor.service" ||
  fail "editor unit: unexpected ExecStart"
grep -q '^Environment=ROOM_CONFIG=/etc/roomcast/room.yaml$' "$units/roomcast-editor.service" ||
  fail "editor unit: room file is not /etc/roomcast/room.yaml"
grep -q '^ExecStart=/usr/bin/roomcast-worker --camera %i ' "$units/roomcast-worker@.service" ||
  fail "worker unit: unexpected ExecStart"
grep -q '^EnvironmentFile=/etc/roomcast/worker-%i.env$' "$units/roomcast-worker@.service" ||
  fail "worker unit: settings are not read from /etc/roomcast/worker-%i.env"
for key in ProtectSystem=strict ProtectHome=yes PrivateTmp=yes NoNewPrivileges=yes \
           DevicePolicy=closed Restart=on-failure; do
  for u in roomcast-editor.service roomcast-worker@.service; do
    grep -qx "$key" "$units/$u" || fail "$u lacks $key"
  done
done
grep -qx 'DeviceAllow=char-video4linux rw' "$units/roomcast-worker@.service" || fail "worker: camera DeviceAllow"
grep -qx 'DeviceAllow=/dev/uinput rw' "$units/roomcast-editor.service" || fail "editor: uinput DeviceAllow"
# /dev/uinput belongs to the dedicated group roomcast-input (made by sysusers, joined by the
# editor's service only), never to group input, whose members could inject into any session.
rule="$stage/usr/lib/udev/rules.d/60-roomcast-uinput.rules"
grep -v '^#' "$rule" | grep -q 'GROUP="roomcast-input"' || fail "udev rule: /dev/uinput is not for group roomcast-input"
grep -v '^#' "$rule" | grep -q 'GROUP="input"' && fail "udev rule: /dev/uinput is given to group input"
grep -Eq '^g[[:space:]]+roomcast-input[[:space:]]' "$stage/usr/lib/sysusers.d/roomcast.conf" ||
  fail "sysusers: no group roomcast-input"
grep -qx 'SupplementaryGroups=roomcast-input' "$units/roomcast-editor.service" ||
  fail "editor: does not join roomcast-input"
grep -q 'addgroup --system roomcast-input' "${ROOMCAST_SOURCE_DIR:?}/deploy/debian/postinst" ||
  fail "postinst: no roomcast-input without systemd-sysusers"
# The variables the worker unit expands are the ones its example env file sets.
for var in EDITOR SOURCE WORKER_ARGS; do
  grep -q "^$var=" "$stage/etc/roomcast/worker-cam1.env.example" || fail "worker env example lacks $var"
done
for var in ROOM_CONFIG EDITOR_ARGS; do
  grep -q "^$var=" "$stage/etc/roomcast/editor.env.example" || fail "editor env example lacks $var"
done

# Every --option in ExecStart and in the example *_ARGS is one the program accepts.
check_options() {  # program, text holding options
  local prog="$1" text="$2" help opt
  help=$("$stage/usr/bin/$prog" --help 2>&1) || fail "$prog --help failed"
  for opt in $(grep -oE -- '--[a-z][a-z-]*' <<<"$text" | sort -u); do
    grep -q -- "$opt" <<<"$help" || fail "$prog has no option $opt (used by its unit or env example)"
  done
}
check_options roomcast-worker "$(grep -h '^ExecStart=\|^WORKER_ARGS=\|^#   --' \
  "$units/roomcast-worker@.service" "$stage/etc/roomcast/worker-cam1.env.example")"
check_options roomcast-editor "$(grep -h '^ExecStart=\|^EDITOR_ARGS=' \
  "$units/roomcast-editor.service" "$stage/etc/roomcast/editor.env.example")"

# systemd-analyze verify: needs no running systemd, but checks that ExecStart is executable,
# so verify copies whose ExecStart names the staged programs. Warnings about our units (an
# unknown key, an unparsable value) fail the test; a verify that cannot run at all here
# (no output about our units) is reported and not held against the units.
verified="skipped (no systemd-analyze)"
if command -v systemd-analyze >/dev/null 2>&1; then
  mkdir -p "$tmp/verify"
  for u in roomcast-editor.service roomcast-worker@.service; do
    sed "s#/usr/bin/#$stage/usr/bin/#g" "$units/$u" >"$tmp/verify/$u"
  done
  set +e
  (cd "$tmp/verify" && SYSTEMD_LOG_COLOR=0 systemd-analyze verify --man=no \
     ./roomcast-editor.service ./roomcast-worker@cam1.service) >"$tmp/verify.log" 2>&1
  rc=$?
  set -e
  if grep -E 'roomcast-(editor|worker@)' "$tmp/verify.log" >"$tmp/ours.log"; then
    cat "$tmp/verify.log"
    fail "systemd-analyze verify complains about the units"
  elif [[ $rc -ne 0 ]]; then
    verified="not possible here (exit $rc, nothing about our units): $(head -1 "$tmp/verify.log")"
  else
    verified="clean"
  fi
fi
echo "deploy_units: $installed programs, 2 units, sysusers/udev/modules-load, 3 examples, docs" \
     "installed; systemd-analyze verify: $verified"
