#!/usr/bin/env bash
# Packs what bench/device_run.sh needs on a machine without a package registry (issue 42): every
# shared library the programs load except glibc's own, into build/device.tar.xz (the Vulkan loader
# apart, used only where that machine has none). Run here after a build; carry the tarball and
# the three programs: build/nrmf, build/test_kernels, build/test_vulkan.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
stage=$(mktemp -d)
trap 'rm -rf "$stage"' EXIT
mkdir -p "$stage/lib" "$stage/vulkan"
for prog in "$build/nrmf" "$build/test_kernels" "$build/test_vulkan"; do
  [ -x "$prog" ] || { echo "pack_device: $prog is missing; build first" >&2; exit 1; }
  ldd "$prog" | awk '/=>/ {print $3}'
done | sort -u | while read -r lib; do
  case "$(basename "$lib")" in
    libc.so.*|libm.so.*|libpthread.so.*|libdl.so.*|librt.so.*|ld-linux*|libresolv.so.*) ;;
    libvulkan.so.*) cp -L "$lib" "$stage/vulkan/" ;;
    *) cp -L "$lib" "$stage/lib/" ;;
  esac
done
tar -C "$stage" -cJf "$build/device.tar.xz" lib vulkan
echo "pack_device: $build/device.tar.xz ($(du -h "$build/device.tar.xz" | cut -f1), $(ls "$stage/lib" | wc -l) libraries)"
