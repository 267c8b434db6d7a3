# Shared by run-tests.sh and run-demo.sh: install missing Debian packages, configure, build.
# Sourced, not run. Honours ROOMCAST_BUILD_DIR (default build/release) and ROOMCAST_JOBS.

ROOMCAST_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ROOMCAST_BUILD_DIR="${ROOMCAST_BUILD_DIR:-$ROOMCAST_ROOT/build/release}"
ROOMCAST_JOBS="${ROOMCAST_JOBS:-$(nproc)}"

roomcast_install_packages() {
  local wanted missing=()
  wanted=$(grep -v '^\s*#' "$ROOMCAST_ROOT/deploy/packages.txt" | sed '/^\s*$/d')
  for pkg in $wanted; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed' || missing+=("$pkg")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "roomcast: installing ${#missing[@]} missing Debian packages: ${missing[*]}"
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "roomcast: need root (or sudo) to install: ${missing[*]}" >&2; return 1; }
    sudo=sudo
  fi
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq || return 1
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null || return 1
}

roomcast_build() {
  cmake -S "$ROOMCAST_ROOT" -B "$ROOMCAST_BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" >/dev/null \
    || { echo "roomcast: cmake configure failed" >&2; return 1; }
  cmake --build "$ROOMCAST_BUILD_DIR" -j "$ROOMCAST_JOBS" || { echo "roomcast: build failed" >&2; return 1; }
}
