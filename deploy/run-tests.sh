#!/usr/bin/env bash
# Installs what roomcast needs (Debian 12), builds it and runs the whole CTest suite.
# Exits non-zero on any failure. Skipped tests (missing hardware or ../shared data) are
# shown as skipped by CTest.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
roomcast_install_packages
roomcast_build
cd "$ROOMCAST_BUILD_DIR"
ctest --output-on-failure -j "$ROOMCAST_JOBS" --timeout 900 "$@"
