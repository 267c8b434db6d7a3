#!/usr/bin/env bash
# The C++ sources are formatted with the project's .clang-format (clang-format 14, Debian 12):
# lists every file that is not, with the first differences, and fails. Fix with
#   git ls-files '*.cpp' '*.hpp' | xargs clang-format -i
# Skips (77) without clang-format or outside a git checkout (a source tarball).
set -uo pipefail
src="${ROOMCAST_SOURCE_DIR:?}"
command -v clang-format >/dev/null || { echo "SKIP: clang-format is not installed (deploy/packages.txt)"; exit 77; }
git -C "$src" rev-parse --show-toplevel >/dev/null 2>&1 || { echo "SKIP: $src is not a git checkout"; exit 77; }
mapfile -t files < <(git -C "$src" ls-files --cached --others --exclude-standard -- '*.cpp' '*.hpp' '*.h' '*.cc')
bad=0
for f in "${files[@]}"; do
  [[ -f "$src/$f" ]] || continue
  if ! out=$(cd "$src" && clang-format --dry-run --Werror "$f" 2>&1); then
    bad=$((bad + 1))
    echo "not formatted: $f"
    echo "$out" | head -n 6 | sed 's/^/    /'
  fi
done
echo "clang-format: ${#files[@]} files checked, $bad not formatted"
[[ $bad -eq 0 ]]
