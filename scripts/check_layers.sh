#!/usr/bin/env bash
# The include order of DESIGN §5 (docs/design.md): kernels/ includes nothing of host/, and a host/
# folder includes only folders at or below its own rank: io, report < motion < import < dataset
# < fields < tto < cli, and python/ (the module) beside cli. Prints every include that breaks it; exits 1 when there is one.
set -euo pipefail
cd "${NRMF_CHECK_ROOT:-$(dirname "$0")/..}"
declare -A rank=([io]=0 [report]=0 [motion]=1 [import]=2 [dataset]=3 [fields]=4 [tto]=5 [cli]=6)
bad=0
if grep -rn '#include "host/' kernels/; then
  echo "check_layers: kernels/ must not include host/" >&2
  bad=1
fi
for dir in host/*/; do
  from=$(basename "$dir")
  [ -n "${rank[$from]+x}" ] || { echo "check_layers: host/$from has no rank in scripts/check_layers.sh" >&2; bad=1; continue; }
  while IFS=: read -r file line text; do
    to=$(sed -E 's@.*#include "host/([a-z_]+)/.*@\1@' <<<"$text")
    if [ -z "${rank[$to]+x}" ] || [ "${rank[$to]}" -gt "${rank[$from]}" ]; then
      echo "$file:$line: host/$from includes host/$to (above it)" >&2
      bad=1
    fi
  done < <(grep -rn '#include "host/' "$dir" || true)
done
# The Python module is a front end beside the CLI: it may use any host/ folder but the CLI's.
if grep -rn '#include "host/cli/' python/; then
  echo "check_layers: python/ must not include host/cli/" >&2
  bad=1
fi
[ "$bad" = 0 ] && echo "check_layers: the include order holds"
exit "$bad"
