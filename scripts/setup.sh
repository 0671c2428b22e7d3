#!/usr/bin/env bash
# Installs the Debian packages nrmf needs (DESIGN §7) and builds build/nrmf and the Python module
# (build/python/nrmf) in Release.
# Usage: scripts/setup.sh [--no-install]   (run as root or with sudo available)
set -euo pipefail
cd "$(dirname "$0")/.."
PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libhdf5-dev zlib1g-dev libomp-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev nlohmann-json3-dev
  libvulkan-dev mesa-vulkan-drivers vulkan-tools vulkan-validationlayers
  glslang-tools spirv-tools
  libfaiss-dev libopenblas-dev
  libzip-dev
  libopenmpi-dev openmpi-bin
  pybind11-dev python3-dev python3-numpy python3-pytest python3-h5py python3-matplotlib python3-torch python3-pip python3-venv
)
if [ "${1:-}" != "--no-install" ]; then
  SUDO=""
  if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${PACKAGES[@]}"
fi
# CI builds with warnings as errors (NRMF_WERROR); a user's build only reports them.
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DNRMF_WERROR="${CI:+ON}"
cmake --build build -j"$(nproc)"
