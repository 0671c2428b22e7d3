"""nrmf.Motion and motion I/O from Python: the CLI's readers and writers, round trips,
states that re-integrate to the motion, and bad input as one-line errors."""
import numpy as np
import pytest

import nrmf
from conftest import WALK, qmul, run_cli


def test_read_bvh_is_nrmf_convert(walk, tmp_path):
    run_cli("convert", "--in", WALK, "--out", tmp_path / "c.bvh", "--joints", tmp_path / "c.npy")
    assert walk.frames == 95 and walk.fps == 30
    assert walk.names[0] == "pelvis" and len(walk.parents) == 22
    np.testing.assert_allclose(walk.joints(), np.load(tmp_path / "c.npy"), atol=1e-6)
    motion, report = nrmf.convert(WALK)
    assert report["frames"] == 95 and report["profile"]
    np.testing.assert_array_equal(motion.rotations, walk.rotations)


def test_bvh_round_trip(walk, tmp_path):
    nrmf.write_bvh(walk, tmp_path / "w.bvh")
    back = nrmf.read_bvh(tmp_path / "w.bvh")
    np.testing.assert_allclose(back.joints(), walk.joints(), atol=1e-5)
    np.testing.assert_allclose(back.offsets, walk.offsets, atol=1e-6)


def test_npz_round_trip_through_the_cli(walk, tmp_path):
    nrmf.write_npz(walk, tmp_path / "w.npz")
    nrmf.write_bvh(walk, tmp_path / "body.bvh")
    z = np.load(tmp_path / "w.npz")
    assert z["poses"].shape == (95, 66) and z["trans"].shape == (95, 3)
    back, _ = nrmf.convert(tmp_path / "w.npz", skeleton=tmp_path / "body.bvh")
    np.testing.assert_allclose(back.joints(), walk.joints(), atol=1e-5)


def test_motion_from_arrays_and_states(walk):
    m = nrmf.Motion(walk.root, walk.rotations, walk.offsets)
    np.testing.assert_array_equal(m.joints(), walk.joints())
    theta, omega, acc = nrmf.states(m)
    assert theta.shape == (95, 21, 4) and omega.shape == (94, 21, 3) and acc.shape == (93, 21, 3)
    # omega_t = Log(R_t^T R_{t+1}) fps: R_t Exp(omega_t / fps) is R_{t+1}.
    xi = omega / 30.0
    a = np.linalg.norm(xi, axis=-1, keepdims=True)
    step = np.concatenate([np.cos(a / 2), np.sinc(a / (2 * np.pi)) / 2 * xi], axis=-1)
    nxt = qmul(theta[:-1], step)
    assert np.abs(np.abs(np.sum(nxt * theta[1:], axis=-1)) - 1).max() < 1e-12
    np.testing.assert_allclose(acc, (omega[1:] - omega[:-1]) * 30.0, atol=1e-9)
    # float32 rotations are unit to rounding: accepted and renormalised.
    m32 = nrmf.Motion(walk.root.astype(np.float32), walk.rotations.astype(np.float32))
    np.testing.assert_allclose(m32.joints()[:, 0], walk.joints()[:, 0], atol=1e-5)


def test_bad_motions_and_files_are_one_line_errors(walk, tmp_path):
    with pytest.raises(ValueError, match=r"rotations: expected shape \(95,22,4\), found \(95,21,4\)"):
        nrmf.Motion(walk.root, walk.rotations[:, 1:])
    bad = walk.rotations.copy()
    bad[3, 5] *= 2
    with pytest.raises(nrmf.Error, match="rotation of joint .* in frame 3 is not a unit quaternion"):
        nrmf.Motion(walk.root, bad)
    with pytest.raises(nrmf.Error, match="nonexistent.bvh"):
        nrmf.read_bvh(tmp_path / "nonexistent.bvh")
    (tmp_path / "broken.bvh").write_text("HIERARCHY\nROOT Hips\n{\n")
    with pytest.raises(nrmf.Error) as e:
        nrmf.read_bvh(tmp_path / "broken.bvh")
    assert "broken.bvh" in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(nrmf.Error):
        nrmf.write_bvh(walk, tmp_path / "no" / "such" / "dir.bvh")
    assert not (tmp_path / "no").exists()
