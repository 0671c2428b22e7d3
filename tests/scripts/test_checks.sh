#!/usr/bin/env bash
# The tree checks that CI runs can fail: scripts/check_layers.sh on an include that breaks the
# order of DESIGN §5, scripts/check_format.sh on a file that differs from .clang-format. Each runs
# on a small tree made here, clean first (must pass), then with the violation (must fail).
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "test_checks: $1" >&2; exit 1; }

mkdir -p "$tmp/layers/kernels/so3" "$tmp/layers/kernels/mlp" "$tmp/layers/host/io" "$tmp/layers/host/cli" "$tmp/layers/python"
echo '#include "kernels/so3/so3.hpp"' >"$tmp/layers/host/cli/a.cpp"
echo '#include "kernels/so3/so3.hpp"' >"$tmp/layers/kernels/mlp/e.cpp"
echo '#include "host/io/npy.hpp"' >"$tmp/layers/host/cli/b.cpp"
NRMF_CHECK_ROOT="$tmp/layers" "$src/scripts/check_layers.sh" >/dev/null || fail "check_layers refused a tree that keeps the order"
echo '#include "host/cli/cli.hpp"' >"$tmp/layers/host/io/c.cpp"
if NRMF_CHECK_ROOT="$tmp/layers" "$src/scripts/check_layers.sh" 2>/dev/null; then fail "check_layers passed host/io including host/cli"; fi
rm "$tmp/layers/host/io/c.cpp"
echo '#include "kernels/mlp/evaluator.hpp"' >"$tmp/layers/kernels/so3/f.cpp"
if NRMF_CHECK_ROOT="$tmp/layers" "$src/scripts/check_layers.sh" 2>/dev/null; then fail "check_layers passed kernels/so3 including kernels/mlp"; fi
rm "$tmp/layers/kernels/so3/f.cpp"
echo '#include "host/io/npy.hpp"' >"$tmp/layers/kernels/so3/d.cpp"
if NRMF_CHECK_ROOT="$tmp/layers" "$src/scripts/check_layers.sh" 2>/dev/null; then fail "check_layers passed kernels/ including host/"; fi

if ! command -v "${CLANG_FORMAT:-clang-format}" >/dev/null; then
  [ -n "${CI:-}" ] && fail "clang-format is missing (CI installs it)"
  echo "test_checks: SKIPPED the format check: clang-format is not installed" >&2
  exit 77
fi
mkdir -p "$tmp/format"
cp "$src/.clang-format" "$tmp/format/"
printf 'int f(int x) { return x + 1; }\n' >"$tmp/format/good.cpp"
git -C "$tmp/format" init -q && git -C "$tmp/format" add . 
NRMF_CHECK_ROOT="$tmp/format" "$src/scripts/check_format.sh" >/dev/null || fail "check_format refused a formatted file"
printf 'int   g(int x){return x+1;}\n' >"$tmp/format/bad.cpp"
git -C "$tmp/format" add bad.cpp
if NRMF_CHECK_ROOT="$tmp/format" "$src/scripts/check_format.sh" 2>/dev/null; then fail "check_format passed a file clang-format changes"; fi
echo "test_checks: both checks pass a clean tree and fail a violation"
