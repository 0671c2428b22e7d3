#!/usr/bin/env bash
# `pip install .` end to end (ctest Python.pip_install): a fresh venv over Debian's packages, the
# package built from this source tree reusing the CMake build ($1), then imported from elsewhere:
# the module, its model and a task come from the venv, not from the build tree.
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
build=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
/usr/bin/python3 -m venv --system-site-packages "$work/venv"
NRMF_PIP_BUILD_DIR="$build" "$work/venv/bin/pip" install --no-build-isolation --no-index -q "$src"
cd "$work"
env -u PYTHONPATH "$work/venv/bin/python" - "$work" "$src" <<'PY'
import sys
import numpy as np
import nrmf
work, src = sys.argv[1], sys.argv[2]
assert nrmf.__file__.startswith(work + "/venv/"), nrmf.__file__
model = nrmf.Model.load()
assert model.path.startswith(work + "/venv/"), model.path
walk = nrmf.read_bvh(src + "/examples/motion/cmu_07_07.bvh")
r = nrmf.denoise(walk, threads=1)
assert r["joints"].shape == (walk.frames, 22, 3) and np.isfinite(r["joints"]).all()
print("pip install: nrmf", nrmf.__version__, "from", nrmf.__file__)
PY
