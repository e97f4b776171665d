#!/usr/bin/env bash
# Every C++ source of the project is formatted by its .clang-format (STYLE.md 9).
# Usage: format_test.sh SRC_DIR [CLANG_FORMAT]
set -uo pipefail
src=$1
cf=${2:-clang-format}
command -v "$cf" >/dev/null || { echo "no $cf: skipped"; exit 77; }
cd "$src" || exit 1
mapfile -t files < <(git ls-files '*.cc' '*.h' 2>/dev/null || find . -name '*.cc' -o -name '*.h')
[ "${#files[@]}" -gt 100 ] || { echo "FAILED: only ${#files[@]} sources found"; exit 1; }
bad=()
for f in "${files[@]}"; do
  "$cf" --dry-run -Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if [ "${#bad[@]}" -gt 0 ]; then
  printf 'not formatted (run: clang-format -i FILE):\n'; printf '  %s\n' "${bad[@]}"
  exit 1
fi
echo "ok: ${#files[@]} sources formatted"
