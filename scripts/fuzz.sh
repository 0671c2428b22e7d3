#!/usr/bin/env bash
# Builds the libFuzzer harnesses (fuzz/, clang + ASan + UBSan) and runs each for SECONDS (default 60),
# seeded with real files from the data directory, the shipped model and small generated files.
# First replays fuzz/regressions/<reader>/ (earlier findings). Any crash, hang, leak or sanitizer
# report fails the run and leaves the input in build-fuzz/artifacts/.
# Usage: scripts/fuzz.sh [SECONDS] [bvh npy camera amass model]     (needs clang and libclang-rt-14-dev)
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH="${1:-60}"
shift || true
TARGETS=("${@:-bvh npy camera amass model}")
TARGETS=(${TARGETS[*]})
DATA="${NRMF_DATA:-../shared/data}"
[ -f build-fuzz/CMakeCache.txt ] || CC=clang CXX=clang++ cmake -S fuzz -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=None
cmake --build build-fuzz -j"$(nproc)"

seeds=build-fuzz/seeds
rm -rf "$seeds" && mkdir -p "$seeds"/{bvh,npy,camera,amass,model} build-fuzz/artifacts
cp fuzz/seeds/bvh/* "$seeds/bvh/"
cp fuzz/seeds/camera/* "$seeds/camera/"
cp fuzz/seeds/amass/* "$seeds/amass/"
cp models/nrmf.h5 "$seeds/model/"
if [ -d "$DATA" ]; then
  for src in bandai_namco cmu; do
    find "$DATA/$src" -name '*.bvh' -size -80k 2>/dev/null | sort | head -3 | xargs -r cp -t "$seeds/bvh/"
  done
fi
if [ -x build/nrmf ]; then
  # Canonical BVH and joints as nrmf writes them.
  build/nrmf generate --frames 8 --count 1 --out "$seeds/npy/generated.npy" --bvh-prefix "$seeds/bvh/generated" >/dev/null 2>&1 || true
  first=$(find "$seeds/bvh" -name 'dataset-*.bvh' | head -1)
  [ -n "$first" ] && build/nrmf convert --in "$first" --out "$seeds/bvh/canonical.bvh" --joints "$seeds/npy/joints.npy" >/dev/null 2>&1 || true
fi

export LSAN_OPTIONS="suppressions=$PWD/fuzz/lsan.supp:print_suppressions=0"
# One target: replay its regressions, then fuzz it; its report goes to build-fuzz/$t.out.
fuzz_one() {
  local t=$1 rc=0
  mkdir -p "build-fuzz/corpus/$t"
  {
    if compgen -G "fuzz/regressions/$t/*" >/dev/null; then
      echo "fuzz: replaying fuzz/regressions/$t"
      "build-fuzz/fuzz_$t" fuzz/regressions/$t/* 2>&1 || rc=1
    fi
    echo "fuzz: $t for ${SECONDS_EACH}s"
    local extra=()
    # The model seed is the shipped 2 MB model: let mutations keep it whole.
    [ "$t" = model ] && extra=(-max_len=2200000)
    if ! "build-fuzz/fuzz_$t" "${extra[@]}" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2560 -print_final_stats=1 \
        -artifact_prefix="build-fuzz/artifacts/$t-" "build-fuzz/corpus/$t" "$seeds/$t" 2>"build-fuzz/$t.log"; then
      rc=1
      tail -40 "build-fuzz/$t.log"
    fi
    grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "build-fuzz/$t.log" | tr '\n' ' '; echo
  } >"build-fuzz/$t.out"
  return $rc
}

# libFuzzer runs one thread: as many targets at a time as there are cores, reports in order.
status=0
jobs_at_once=$(nproc)
pids=()
for t in "${TARGETS[@]}"; do
  fuzz_one "$t" &
  pids+=($!)
  if [ "${#pids[@]}" -ge "$jobs_at_once" ]; then
    wait "${pids[0]}" || status=1
    pids=("${pids[@]:1}")
  fi
done
for p in "${pids[@]}"; do wait "$p" || status=1; done
for t in "${TARGETS[@]}"; do cat "build-fuzz/$t.out"; done
exit $status
