#!/usr/bin/env bash
# The include order of DESIGN §5 (docs/design.md): kernels/ includes nothing of host/; a kernels/
# folder includes only folders at or below its own rank: so3, parallel < skeleton < mlp < priors
# < projection < vulkan; a host/ folder likewise: io, report < motion < import < dataset < priors
# < model < training < tto < benchmark < cli, and python/ (the module) beside cli. Prints every include that
# breaks it; exits 1 when there is one.
set -euo pipefail
cd "${NRMF_CHECK_ROOT:-$(dirname "$0")/..}"
bad=0
if grep -rn '#include "host/' kernels/; then
  echo "check_layers: kernels/ must not include host/" >&2
  bad=1
fi
# check_tree ROOT RANKS...: every ROOT/<folder>/ includes only ROOT/<folder>s of its rank or below.
check_tree() {
  local root=$1
  shift
  declare -A rank=()
  for kv in "$@"; do rank[${kv%=*}]=${kv#*=}; done
  for dir in "$root"/*/; do
    [ -d "$dir" ] || continue
    local from
    from=$(basename "$dir")
    [ -n "${rank[$from]+x}" ] || { echo "check_layers: $root/$from has no rank in scripts/check_layers.sh" >&2; bad=1; continue; }
    while IFS=: read -r file line text; do
      local to
      to=$(sed -E "s@.*#include \"$root/([a-z_0-9]+)/.*@\\1@" <<<"$text")
      if [ -z "${rank[$to]+x}" ] || [ "${rank[$to]}" -gt "${rank[$from]}" ]; then
        echo "$file:$line: $root/$from includes $root/$to (above it)" >&2
        bad=1
      fi
    done < <(grep -rn "#include \"$root/[a-z_0-9]*/" "$dir" || true)
  done
}
check_tree kernels so3=0 parallel=0 skeleton=1 mlp=2 priors=3 projection=4 vulkan=5
check_tree host io=0 report=0 motion=1 import=2 dataset=3 priors=4 model=5 training=6 tto=7 benchmark=8 cli=9
# The Python module is a front end beside the CLI: it may use any host/ folder but the CLI's.
if grep -rn '#include "host/cli/' python/; then
  echo "check_layers: python/ must not include host/cli/" >&2
  bad=1
fi
[ "$bad" = 0 ] && echo "check_layers: the include order holds"
exit "$bad"
