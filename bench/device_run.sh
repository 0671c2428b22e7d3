#!/usr/bin/env bash
# The GPU machine's run (issue 42; docs/performance.md "On a GPU machine"): what Vulkan sees
# there, the Vulkan parity tests and `nrmf bench --json`, everything written to OUT; under 5
# minutes on 16 cores. Runs from a build made elsewhere: programs in build/, the libraries of
# bench/pack_device.sh in build/device.tar.xz, used only where the machine lacks them.
# Usage: bench/device_run.sh OUT [BENCH_SECONDS]   (rehearsed on lavapipe: bench/device_run.sh /tmp/dev)
set -uo pipefail
cd "$(dirname "$0")/.."
root=$PWD
out=${1:?usage: bench/device_run.sh OUT [BENCH_SECONDS]}
bench_seconds=${2:-150}
mkdir -p "$out"
out=$(cd "$out" && pwd)
exec > >(tee "$out/log.txt") 2>&1
step() { printf '\n== %s (%s s)\n' "$1" "$SECONDS"; }

step "machine"
uname -a
grep -E '^(PRETTY_NAME|VERSION_ID)=' /etc/os-release 2>/dev/null
ldd --version 2>&1 | head -1
echo "cores: $(nproc)"
grep -m1 'model name' /proc/cpuinfo
if command -v nvidia-smi >/dev/null; then
  nvidia-smi -L
  nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.max.sm --format=csv
  nvidia-smi >"$out/nvidia-smi.txt" 2>&1
else
  echo "nvidia-smi: not on PATH"
fi

step "vulkan drivers"
icd_dirs="/usr/share/vulkan/icd.d /etc/vulkan/icd.d /usr/local/share/vulkan/icd.d /etc/glvnd /usr/share/glvnd"
found_nvidia_icd=0
for d in $icd_dirs; do
  [ -d "$d" ] || continue
  for f in "$d"/*.json; do
    [ -f "$f" ] || continue
    echo "--- $f"; cat "$f"; echo
    grep -qi nvidia "$f" && found_nvidia_icd=1
  done
done
nvidia_lib=$( (ldconfig -p 2>/dev/null | awk '/libGLX_nvidia.so.0/ {print $NF; exit}'; find / -xdev -name 'libGLX_nvidia.so.0' 2>/dev/null | head -1) | head -1)
echo "libGLX_nvidia.so.0 (NVIDIA's Vulkan driver): ${nvidia_lib:-not found}"
ls /dev/nvidia* 2>/dev/null | tr '\n' ' '; echo
if [ "$found_nvidia_icd" = 0 ] && [ -n "$nvidia_lib" ]; then
  # The driver is there but no manifest names it (a container given the compute capability only):
  # a manifest of our own points the loader at it.
  cat >"$out/nvidia_icd.json" <<JSON
{"file_format_version": "1.0.0", "ICD": {"library_path": "$nvidia_lib", "api_version": "1.3.0"}}
JSON
  export VK_ICD_FILENAMES="$out/nvidia_icd.json${VK_ICD_FILENAMES:+:$VK_ICD_FILENAMES}"
  echo "no NVIDIA ICD manifest; wrote $out/nvidia_icd.json and set VK_ICD_FILENAMES"
fi

step "libraries"
if [ -f build/device.tar.xz ]; then
  lib=$(mktemp -d)
  tar -C "$lib" -xJf build/device.tar.xz
  missing=$(ldd build/nrmf build/test_kernels build/test_vulkan 2>/dev/null | grep -c 'not found')
  if [ "$missing" -gt 0 ]; then
    echo "$missing libraries missing here; using the packed ones"
    export LD_LIBRARY_PATH="$lib/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  fi
  if ! ldconfig -p 2>/dev/null | grep -q 'libvulkan.so.1 '; then
    echo "no Vulkan loader here; using the packed libvulkan.so.1"
    export LD_LIBRARY_PATH="$lib/vulkan${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  fi
fi
ldd build/nrmf | grep -E 'not found|vulkan' || true
command -v vulkaninfo >/dev/null && vulkaninfo --summary >"$out/vulkaninfo.txt" 2>&1 && cat "$out/vulkaninfo.txt" | head -60 \
  || echo "vulkaninfo: not installed (nrmf info lists the devices below)"
# The test programs find the model at the path the build was made in.
built_in=$(strings build/test_vulkan | grep -m1 -o '/[^ ]*/models/nrmf.h5' | sed 's|/models/nrmf.h5||')
if [ -n "$built_in" ] && [ ! -e "$built_in" ] && mkdir -p "$(dirname "$built_in")" 2>/dev/null; then ln -s "$root" "$built_in"; fi

step "nrmf info"
timeout 60 build/nrmf info 2>&1 | tee "$out/info.txt"

step "vulkan parity tests"
timeout 120 build/test_kernels --gtest_filter='*Vulkan*' --gtest_output="json:$out/parity.json" >"$out/parity.txt" 2>&1
echo "test_kernels (Vulkan parity sweep): exit $?, $(grep -c '^\[       OK' "$out/parity.txt") passed, $(grep -c '^\[  FAILED  \].*ms)' "$out/parity.txt") failed, $(grep -c '^\[  SKIPPED' "$out/parity.txt") skipped"
timeout 120 build/test_vulkan --gtest_output="json:$out/test_vulkan.json" >"$out/test_vulkan.txt" 2>&1
echo "test_vulkan: exit $?"
grep -E '^\[  (FAILED|SKIPPED) |no Vulkan device' "$out/parity.txt" "$out/test_vulkan.txt" | sort -u | head -20

step "nrmf bench"
timeout "$bench_seconds" build/nrmf bench --model models/nrmf.h5 --cell-budget 10 --json "$out/bench.json" 2>&1 | tee "$out/bench.txt"
echo "nrmf bench: exit ${PIPESTATUS[0]}"
step "nrmf bench, trajectory field"
timeout 60 build/nrmf bench --model models/nrmf.h5 --field trajectory --backends cpu,vulkan --batches 1,256,4096,65536 --cell-budget 10 \
  --json "$out/bench_trajectory.json" 2>&1 | tee "$out/bench_trajectory.txt"
echo "nrmf bench (trajectory): exit ${PIPESTATUS[0]}"
step "done"
