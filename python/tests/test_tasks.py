"""The tasks from Python equal the same commands: for the same inputs, seed and
threads, nrmf.denoise / inbetween / fit2d / generate give the joints `nrmf` writes (its float32
files to the bit) and the same energies to 1e-9; bad input raises the command's words."""
import json
import shutil

import numpy as np
import pytest

import nrmf
from conftest import WALK, run_cli

CAMERA = {"fx": 1000, "fy": 1000, "cx": 500, "cy": 500, "width": 1000, "height": 1000,
          "R": [[1, 0, 0], [0, -1, 0], [0, 0, -1]], "t": [0, 1, 6]}


@pytest.fixture(autouse=True)
def one_thread():
    nrmf.set_threads(1)
    yield
    nrmf.set_threads(0)


def noisy_joints(walk, frames=60, sigma=0.03):
    rng = np.random.default_rng(3)
    j = walk.joints()[:frames]
    return j + sigma * rng.standard_normal(j.shape)


def keypoints(walk, frames=45):
    """The walk's joints seen by CAMERA, full confidence."""
    X = walk.joints()[:frames]
    R, t = np.array(CAMERA["R"], float), np.array(CAMERA["t"], float)
    c = X @ R.T + t
    uv = np.stack([CAMERA["fx"] * c[..., 0] / c[..., 2] + CAMERA["cx"], CAMERA["fy"] * c[..., 1] / c[..., 2] + CAMERA["cy"]], -1)
    return np.concatenate([uv, np.ones((*uv.shape[:2], 1))], -1)


def energies_match(py, cli_metrics_path):
    cli = json.load(open(cli_metrics_path))
    assert py["energy_final"] == pytest.approx(cli["energy_final"], rel=1e-9)
    assert [s["energy_end"] for s in py["stages"]] == pytest.approx([s["energy_end"] for s in cli["stages"]], rel=1e-9)


def test_denoise_equals_nrmf_denoise(model, walk, tmp_path):
    y = noisy_joints(walk)
    np.save(tmp_path / "in.npy", y.astype(np.float32))
    run_cli("denoise", "--in", tmp_path / "in.npy", "--out", tmp_path / "out.npy", "--threads", 1, "--backend", "cpu",
            "--metrics-out", tmp_path / "m.json")
    r = nrmf.denoise(y.astype(np.float32), model=model)
    assert r["joints"].shape == (60, 22, 3) and r["motion"].frames == 60
    np.testing.assert_array_equal(r["joints"].astype(np.float32), np.load(tmp_path / "out.npy"))
    energies_match(r["metrics"], tmp_path / "m.json")
    assert r["metrics"]["priors"] == "pose,rotation,velocity,acceleration,window,trajectory,score" == nrmf.PRIORS
    # The priors change the result (the ablation switch reaches the optimiser).
    none = nrmf.denoise(y.astype(np.float32), model=model, priors="none")
    assert np.abs(none["joints"] - r["joints"]).max() > 1e-4


def test_denoise_with_hidden_joints(model, walk):
    y = noisy_joints(walk, frames=30)
    vis = np.ones((30, 22))
    vis[5:9, 20] = 0
    y[5:9, 20] = np.nan
    r = nrmf.denoise(y, model=model, visibility=vis)
    assert np.all(np.isfinite(r["joints"]))
    with pytest.raises(nrmf.Error, match=r"joints: non-finite value at \[5,19\].*of a seen joint"):
        y2 = y.copy()
        y2[5, 19] = np.nan
        nrmf.denoise(y2, model=model, visibility=vis)
    with pytest.raises(nrmf.Error, match=r"visibility: expected shape \(30,22\), found \(30,21\)"):
        nrmf.denoise(y, model=model, visibility=vis[:, 1:])


def test_denoise_bad_input(model, walk):
    with pytest.raises(nrmf.Error, match="joints: denoising needs at least 3 frames, found 2"):
        nrmf.denoise(noisy_joints(walk)[:2], model=model)
    with pytest.raises(nrmf.Error, match=r"joints: expected shape \(\*,22,3\), found \(60,21,3\)"):
        nrmf.denoise(noisy_joints(walk)[:, 1:], model=model)
    with pytest.raises(nrmf.Error, match="shoulder"):
        nrmf.denoise(noisy_joints(walk), model=model, priors="pose,shoulder")


def test_inbetween_equals_nrmf_inbetween(model, walk, tmp_path):
    run_cli("inbetween", "--in", WALK, "--gap", "30:60", "--out", tmp_path / "f.bvh", "--joints", tmp_path / "f.npy",
            "--threads", 1, "--backend", "cpu")
    r = nrmf.inbetween(walk, (30, 60), model=model)
    np.testing.assert_array_equal(r["joints"].astype(np.float32), np.load(tmp_path / "f.npy"))
    np.testing.assert_array_equal(r["joints"][:30], walk.joints()[:30])
    slerp = nrmf.inbetween(walk, (30, 60), method="slerp")
    assert np.abs(slerp["joints"] - r["joints"]).max() > 1e-3
    with pytest.raises(nrmf.Error, match="gap"):
        nrmf.inbetween(walk, (0, 10), model=model)


def test_inbetween_library_equals_nrmf_inbetween_library(model, walk, tmp_path):
    (tmp_path / "lib").mkdir()
    shutil.copy(WALK, tmp_path / "lib" / "walk.bvh")
    run_cli("inbetween", "--in", WALK, "--gap", "30:60", "--out", tmp_path / "f.bvh", "--joints", tmp_path / "f.npy",
            "--library", tmp_path / "lib", "--library-k", 1, "--threads", 1, "--backend", "cpu")
    r = nrmf.inbetween(walk, (30, 60), model=model, library=[walk], library_k=1)
    np.testing.assert_array_equal(r["joints"].astype(np.float32), np.load(tmp_path / "f.npy"))
    plain = nrmf.inbetween(walk, (30, 60), model=model, priors="pose,velocity,acceleration")
    truth = walk.joints()[30:60]
    assert np.abs(r["joints"][30:60] - truth).mean() < 0.5 * np.abs(plain["joints"][30:60] - truth).mean()
    # By default the model's own library (its training trials) fills the gap, as the CLI's does.
    run_cli("inbetween", "--in", WALK, "--gap", "30:60", "--out", tmp_path / "d.bvh", "--joints", tmp_path / "d.npy",
            "--threads", 1, "--backend", "cpu")
    default = nrmf.inbetween(walk, (30, 60), model=model)
    np.testing.assert_array_equal(default["joints"].astype(np.float32), np.load(tmp_path / "d.npy"))
    assert np.abs(default["joints"][30:60] - plain["joints"][30:60]).max() > 1e-3
    with pytest.raises(ValueError, match="library"):
        nrmf.inbetween(walk, (30, 60), method="slerp", library=[walk])
    with pytest.raises(ValueError, match="library"):
        nrmf.inbetween(walk, (30, 60), model=model, priors="pose", library=[walk])
    # A MotionLibrary kept for many calls gives what the list gives.
    lib = nrmf.MotionLibrary([walk])
    assert lib.clips == 1 and lib.frames == walk.frames
    for _ in range(2):
        again = nrmf.inbetween(walk, (30, 60), model=model, library=lib, library_k=1)
        np.testing.assert_array_equal(again["joints"], r["joints"])
    with pytest.raises(ValueError, match="clips"):
        nrmf.MotionLibrary([np.zeros((5, 21, 3))])


def test_fit2d_equals_nrmf_fit2d(model, walk, tmp_path):
    kp = keypoints(walk)
    np.save(tmp_path / "kp.npy", kp.astype(np.float32))
    (tmp_path / "cam.json").write_text(json.dumps(CAMERA))
    nrmf.write_bvh(walk, tmp_path / "body.bvh")
    run_cli("fit2d", "--keypoints", tmp_path / "kp.npy", "--camera", tmp_path / "cam.json", "--bones", tmp_path / "body.bvh",
            "--out", tmp_path / "o.npy", "--threads", 1, "--backend", "cpu", "--metrics-out", tmp_path / "m.json")
    kp32 = kp.astype(np.float32)
    r = nrmf.fit2d(kp32, CAMERA, model=model, bones=str(tmp_path / "body.bvh"))
    np.testing.assert_array_equal(r["joints"].astype(np.float32), np.load(tmp_path / "o.npy"))
    energies_match(r["metrics"], tmp_path / "m.json")
    # A camera file and a Motion's bones give the same as a camera dict and the bones' file.
    other = nrmf.fit2d(kp32, str(tmp_path / "cam.json"), model=model, bones=nrmf.read_bvh(tmp_path / "body.bvh"))
    np.testing.assert_array_equal(other["joints"], r["joints"])
    err = np.linalg.norm(r["joints"] - walk.joints()[:45], axis=-1).mean()
    assert err < 0.3, err


# OpenPose BODY_25's order (doc/02_output.md) by the canonical joint each name is, None where none is.
BODY25 = ["head-nose", 12, 17, 19, 21, 16, 18, 20, 0, 2, 5, 8, 1, 4, 7, "eye", "eye", "rear", "lear", "ltoe+", "ltoe-", "heel",
          "rtoe+", "rtoe-", "heel"]


def test_fit2d_reads_body25_as_the_canonical_joints_it_maps(model, walk, tmp_path):
    """A BODY_25 array written from canonical keypoints by its names fits as the canonical keypoints
    with the joints BODY_25 lacks (spine, collars) missing, through the CLI and Python alike."""
    kp = keypoints(walk).astype(np.float64)
    T = kp.shape[0]
    body = np.zeros((T, 25, 3))
    side = np.array([4.0, 0.0, 0.0])
    for k, src in enumerate(BODY25):
        if isinstance(src, int):
            body[:, k] = kp[:, src]
        elif src in ("rear", "lear"):
            body[:, k] = kp[:, 15] + (side if src == "lear" else -side)
        elif src.startswith("ltoe") or src.startswith("rtoe"):
            body[:, k] = kp[:, 10 if src[0] == "l" else 11] + (side if src.endswith("+") else -side)
        else:
            body[:, k] = [-300.0, -300.0, 0.9]
    np.save(tmp_path / "body25.npy", body)
    (tmp_path / "cam.json").write_text(json.dumps(CAMERA))
    run_cli("fit2d", "--keypoints", tmp_path / "body25.npy", "--keypoint-format", "body25", "--camera", tmp_path / "cam.json",
            "--height", 1.6, "--out", tmp_path / "o.npy", "--threads", 1, "--backend", "cpu")
    r = nrmf.fit2d(body, CAMERA, model=model, height=1.6, keypoint_format="body25")
    np.testing.assert_array_equal(r["joints"].astype(np.float32), np.load(tmp_path / "o.npy"))
    canon = kp.copy()
    canon[:, [3, 6, 9, 13, 14], 2] = 0
    ref = nrmf.fit2d(canon, CAMERA, model=model, height=1.6)
    np.testing.assert_allclose(r["joints"], ref["joints"], atol=1e-6)
    with pytest.raises(nrmf.Error, match="coco18 has 18 keypoints"):
        nrmf.fit2d(body, CAMERA, model=model, keypoint_format="coco18")


def test_fit2d_bad_input(model, walk):
    kp = keypoints(walk)
    kp[2, 3, 2] = -1
    with pytest.raises(nrmf.Error, match=r"keypoints: confidence at \[2,3,2\].* is negative"):
        nrmf.fit2d(kp, CAMERA, model=model)
    with pytest.raises(nrmf.Error, match="camera"):
        nrmf.fit2d(keypoints(walk), dict(CAMERA, fx=-1), model=model)
    with pytest.raises(ValueError, match="height or bones"):
        nrmf.fit2d(keypoints(walk), CAMERA, model=model, height=1.7, bones=walk)


def test_generate_equals_nrmf_generate(model, tmp_path):
    run_cli("generate", "--frames", 30, "--count", 2, "--seed", 5, "--out", tmp_path / "g.npy", "--threads", 1, "--backend", "cpu")
    r = nrmf.generate(30, 2, seed=5, model=model)
    assert r["joints"].shape == (2, 30, 22, 3) and len(r["motions"]) == 2
    np.testing.assert_array_equal(r["joints"].astype(np.float32), np.load(tmp_path / "g.npy"))
    other = nrmf.generate(30, 1, seed=6, model=model)
    assert np.abs(other["joints"][0] - r["joints"][0]).max() > 1e-3


def test_langevin_generate_equals_nrmf_generate(model, tmp_path):
    """The trajectory field's sampler through both, and the same refusal of another sampler."""
    run_cli("generate", "--frames", 30, "--sampler", "langevin", "--seed", 5, "--out", tmp_path / "g.npy", "--threads", 1,
            "--backend", "cpu")
    r = nrmf.generate(30, 1, seed=5, model=model, sampler="langevin")
    np.testing.assert_array_equal(r["joints"].astype(np.float32), np.load(tmp_path / "g.npy"))
    integrated = nrmf.generate(30, 1, seed=5, model=model)
    assert np.abs(integrated["joints"] - r["joints"]).max() > 1e-2
    with pytest.raises(Exception, match="integrator, langevin or score"):
        nrmf.generate(30, model=model, sampler="gibbs")


def test_score_generate_equals_nrmf_generate(model, tmp_path):
    """The window denoiser's sampler (the reverse-time SDE) through both; it is not Langevin's."""
    run_cli("generate", "--frames", 30, "--sampler", "score", "--seed", 5, "--out", tmp_path / "g.npy", "--threads", 1,
            "--backend", "cpu")
    r = nrmf.generate(30, 1, seed=5, model=model, sampler="score")
    np.testing.assert_array_equal(r["joints"].astype(np.float32), np.load(tmp_path / "g.npy"))
    langevin = nrmf.generate(30, 1, seed=5, model=model, sampler="langevin")
    assert np.abs(langevin["joints"] - r["joints"]).max() > 1e-2


def test_generate_from_a_start_motion(model, walk, tmp_path):
    run_cli("generate", "--frames", 20, "--from", WALK, "--out", tmp_path / "g.npy", "--threads", 1, "--backend", "cpu")
    r = nrmf.generate(20, start=walk, model=model)
    np.testing.assert_array_equal(r["joints"].astype(np.float32), np.load(tmp_path / "g.npy"))
    with pytest.raises(ValueError, match="frames must be at least 2"):
        nrmf.generate(1, model=model)


def test_denoise_in_a_scene_equals_nrmf_denoise_scene(model, walk, tmp_path):
    """A PROX-format scene (a floor 3 cm above the clip's lowest joint) through both."""
    y = noisy_joints(walk, frames=40).astype(np.float32)
    np.save(tmp_path / "in.npy", y)
    top = float(walk.joints()[:40, :, 1].min()) + 0.03
    ys = np.linspace(top - 1, top + 2, 8)
    grid = np.broadcast_to((ys - top)[None, :, None], (8, 8, 8)).astype(np.float32)
    np.save(tmp_path / "room_sdf.npy", np.ascontiguousarray(grid))
    (tmp_path / "room.json").write_text(json.dumps({"min": [-4, top - 1, -4], "max": [4, top + 2, 4], "dim": 8}))
    run_cli("denoise", "--in", tmp_path / "in.npy", "--out", tmp_path / "out.npy", "--scene", tmp_path / "room.json",
            "--threads", 1, "--backend", "cpu")
    r = nrmf.denoise(y, model=model, scene=tmp_path / "room.json")
    np.testing.assert_array_equal(r["joints"].astype(np.float32), np.load(tmp_path / "out.npy"))
    plain = nrmf.denoise(y, model=model)
    assert r["joints"][..., 1].min() > plain["joints"][..., 1].min()
    with pytest.raises(nrmf.Error, match="room_sdf.npy"):
        (tmp_path / "room_sdf.npy").unlink()
        nrmf.denoise(y, model=model, scene=tmp_path / "room.json")
