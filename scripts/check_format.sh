#!/usr/bin/env bash
# The tree's C++ follows .clang-format (DESIGN §7 toolchain): prints every tracked C++ file that
# clang-format would change and exits 1 when there is one. Fix with: clang-format -i FILE.
set -euo pipefail
cd "${NRMF_CHECK_ROOT:-$(dirname "$0")/..}"
CLANG_FORMAT=${CLANG_FORMAT:-clang-format}
command -v "$CLANG_FORMAT" >/dev/null || { echo "check_format: $CLANG_FORMAT not found (apt-get install clang-format)" >&2; exit 1; }
bad=0
while IFS= read -r f; do
  if ! "$CLANG_FORMAT" --dry-run -Werror "$f" 2>/dev/null; then
    echo "check_format: $f differs from .clang-format" >&2
    bad=1
  fi
done < <(git ls-files '*.cpp' '*.hpp' '*.h' '*.inc')
[ "$bad" = 0 ] && echo "check_format: every C++ file follows .clang-format"
exit "$bad"
