"""Shared fixtures of the Python module's tests: the module, the shipped model, the nrmf binary
and the shipped CMU walk (CMake's ctest entries set PYTHONPATH, NRMF_BINARY, NRMF_SOURCE_DIR)."""
import os
import subprocess

import numpy as np
import pytest

import nrmf

SOURCE = os.environ.get("NRMF_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
BINARY = os.environ.get("NRMF_BINARY", os.path.join(SOURCE, "build", "nrmf"))
WALK = os.path.join(SOURCE, "examples", "motion", "cmu_07_07.bvh")


@pytest.fixture(scope="session")
def model():
    return nrmf.Model.load()


@pytest.fixture(scope="session")
def walk():
    return nrmf.read_bvh(WALK)


def run_cli(*args):
    """Runs the nrmf binary; fails the test with its stderr when it fails."""
    r = subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r


def random_quats(rng, shape, angle=0.4):
    """Unit quaternions (shape..., 4) of rotations up to about `angle` rad, w >= 0."""
    axis = rng.standard_normal((*shape, 3))
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    half = 0.5 * angle * rng.random((*shape, 1))
    return np.concatenate([np.cos(half), np.sin(half) * axis], axis=-1)


def exp_quat(xi):
    """Exp of so(3) vectors (..., 3) as quaternions (..., 4)."""
    a = np.linalg.norm(xi, axis=-1, keepdims=True)
    s = np.where(a > 1e-12, np.sin(0.5 * a) / np.maximum(a, 1e-300), 0.5)
    return np.concatenate([np.cos(0.5 * a), s * xi], axis=-1)


def qmul(a, b):
    w1, x1, y1, z1 = np.moveaxis(a, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(b, -1, 0)
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=-1)
