"""What a user of the module meets (issue 41): every task keyword of docs/python.md's task list
equals the command's flag to the bit (model as a path, priors as a list, threads, backend, seed,
truth, report), units and axes checked and converted as the CLI's, short TypeErrors, the joints
rule of project, quaternions far from unit norm refused, Motion slicing, nrmf.view."""
import json
import os

import numpy as np
import pytest

import nrmf
from conftest import SOURCE, WALK, run_cli

MODEL = f"{SOURCE}/models/nrmf.h5"


def noisy(walk, frames=45):
    rng = np.random.default_rng(5)
    return (walk.joints()[:frames] + 0.03 * rng.standard_normal((frames, 22, 3))).astype(np.float32)


def test_denoise_with_every_keyword_equals_the_command(walk, tmp_path):
    y, truth = noisy(walk), walk.joints()[:45].astype(np.float32)
    np.save(tmp_path / "y.npy", y)
    np.save(tmp_path / "t.npy", truth)
    run_cli("denoise", "--in", tmp_path / "y.npy", "--out", tmp_path / "o.npy", "--model", MODEL, "--priors", "pose,velocity,window,score",
            "--threads", 1, "--backend", "cpu", "--seed", 3, "--truth", tmp_path / "t.npy", "--report", tmp_path / "cli_report",
            "--metrics-out", tmp_path / "m.json")
    nrmf.set_threads(2)
    r = nrmf.denoise(y, model=MODEL, priors=["pose", "velocity", "window", "score"], threads=1, backend="cpu", seed=3,
                     truth=tmp_path / "t.npy", report=tmp_path / "py_report")
    np.testing.assert_array_equal(r["joints"].astype(np.float32), np.load(tmp_path / "o.npy"))
    cli = json.load(open(tmp_path / "m.json"))
    assert r["metrics"]["truth"] == pytest.approx(cli["truth"], rel=1e-12)
    assert r["metrics"]["truth"]["result_mpjpe_mm"] < r["metrics"]["truth"]["input_mpjpe_mm"]
    assert r["metrics"]["stages_at_cap"] == cli["stages_at_cap"] and r["metrics"]["attention"] == cli["attention"] == []
    for name in ("index.html", "view.html", "change.svg", "fields.svg", "error.svg", "report.json"):
        assert (tmp_path / "py_report" / name).exists() and (tmp_path / "cli_report" / name).exists(), name
    assert "MPJPE against the truth" in (tmp_path / "py_report" / "index.html").read_text()
    assert nrmf._nrmf.requested_threads() == 2, "threads=1 was the call's only"
    nrmf.set_threads(0)
    # --keep-scale is keep_scale, and a different problem than the scaled default.
    run_cli("denoise", "--in", tmp_path / "y.npy", "--out", tmp_path / "k.npy", "--model", MODEL, "--priors", "pose,window,score",
            "--threads", 1, "--backend", "cpu", "--keep-scale")
    k = nrmf.denoise(y, model=MODEL, priors="pose,window,score", threads=1, backend="cpu", keep_scale=True)
    np.testing.assert_array_equal(k["joints"].astype(np.float32), np.load(tmp_path / "k.npy"))
    scaled = nrmf.denoise(y, model=MODEL, priors="pose,window,score", threads=1, backend="cpu")
    assert np.abs(scaled["joints"] - k["joints"]).max() > 1e-4
    # A file where the report folder should be fails before any work, as the command does.
    (tmp_path / "taken").write_text("x")
    with pytest.raises(nrmf.Error, match="not a folder"):
        nrmf.denoise(y, report=tmp_path / "taken")


def test_denoise_of_a_rig_motion_equals_the_command_on_the_bvh(walk, tmp_path):
    run_cli("denoise", "--in", WALK, "--out", tmp_path / "o.npy", "--threads", 1, "--backend", "cpu")
    r = nrmf.denoise(walk, threads=1, backend="cpu")
    np.testing.assert_array_equal(r["joints"].astype(np.float32), np.load(tmp_path / "o.npy"))
    # The rig's bones were held.
    np.testing.assert_allclose(np.linalg.norm(r["motion"].offsets, axis=-1), np.linalg.norm(walk.offsets, axis=-1), atol=1e-9)


def test_a_denoised_rig_clip_goes_back_onto_its_rig_as_the_command_writes_it(tmp_path):
    cmu = os.path.join(os.environ.get("NRMF_TEST_DATA", f"{SOURCE}/../shared/data"), "cmu", "07_01.bvh")
    if not os.path.exists(cmu):
        if os.environ.get("CI"):
            pytest.fail(f"data not found: {cmu}")
        pytest.skip(f"data not found: {cmu}")
    run_cli("denoise", "--in", cmu, "--out", tmp_path / "cli.bvh", "--threads", 1, "--backend", "cpu")
    r = nrmf.denoise(nrmf.read_bvh(cmu), threads=1, backend="cpu")
    nrmf.write_bvh(r["motion"], tmp_path / "py.bvh", rig=cmu)
    assert (tmp_path / "py.bvh").read_text() == (tmp_path / "cli.bvh").read_text()
    assert "LHipJoint" in (tmp_path / "py.bvh").read_text()  # CMU's own joints, at its 120 fps


def test_inbetween_and_fit2d_and_generate_take_the_same_keywords(walk, tmp_path):
    run_cli("inbetween", "--in", WALK, "--gap", "30:50", "--out", tmp_path / "f.bvh", "--joints", tmp_path / "f.npy",
            "--model", MODEL, "--priors", "pose,velocity,library", "--threads", 1, "--backend", "cpu", "--truth", WALK,
            "--metrics-out", tmp_path / "m.json")
    r = nrmf.inbetween(walk, (30, 50), model=MODEL, priors=("pose", "velocity", "library"), threads=1, backend="cpu", truth=walk)
    np.testing.assert_array_equal(r["joints"].astype(np.float32), np.load(tmp_path / "f.npy"))
    assert r["metrics"]["truth"] == pytest.approx(json.load(open(tmp_path / "m.json"))["truth"], rel=1e-12)
    # fit2d: keypoints of the walk through a camera, its bones from the walk's BVH, truth and report.
    cam = {"fx": 1000, "fy": 1000, "cx": 500, "cy": 500, "width": 1000, "height": 1000,
           "R": [[1, 0, 0], [0, -1, 0], [0, 0, -1]], "t": [0, 1, 6]}
    X = walk.joints()[:40]
    c = X @ np.array(cam["R"], float).T + np.array(cam["t"], float)
    kp = np.concatenate([1000 * c[..., :2] / c[..., 2:] * [1, 1] + 500, np.ones((40, 22, 1))], -1).astype(np.float32)
    np.save(tmp_path / "kp.npy", kp)
    np.save(tmp_path / "truth.npy", X.astype(np.float32))
    (tmp_path / "cam.json").write_text(json.dumps(cam))
    run_cli("fit2d", "--keypoints", tmp_path / "kp.npy", "--camera", tmp_path / "cam.json", "--bones", WALK, "--out", tmp_path / "k.npy",
            "--model", MODEL, "--priors", "pose,velocity,rotation", "--threads", 1, "--backend", "cpu", "--truth", tmp_path / "truth.npy",
            "--report", tmp_path / "k_cli", "--metrics-out", tmp_path / "k.json")
    k = nrmf.fit2d(kp, cam, bones=WALK, model=MODEL, priors=["pose", "velocity", "rotation"], threads=1, backend="cpu",
                   truth=tmp_path / "truth.npy", report=tmp_path / "k_py")
    np.testing.assert_array_equal(k["joints"].astype(np.float32), np.load(tmp_path / "k.npy"))
    assert k["metrics"]["truth"] == pytest.approx(json.load(open(tmp_path / "k.json"))["truth"], rel=1e-12)
    assert (tmp_path / "k_py" / "index.html").exists()
    run_cli("generate", "--frames", 20, "--count", 2, "--seed", 9, "--out", tmp_path / "g.npy", "--model", MODEL, "--threads", 1,
            "--backend", "cpu", "--report", tmp_path / "g_cli")
    g = nrmf.generate(20, 2, seed=9, model=MODEL, threads=1, backend="cpu", report=tmp_path / "g_py")
    np.testing.assert_array_equal(g["joints"].astype(np.float32), np.load(tmp_path / "g.npy"))
    assert (tmp_path / "g_py" / "view.html").exists() and g["metrics"]["seed"] == 9
    drawn = [nrmf.generate(10, seed=None)["metrics"]["seed"] for _ in range(2)]
    assert drawn[0] != drawn[1], "no seed draws one, as the command does"


def test_units_and_axes_as_the_command_checks_them(walk, tmp_path):
    y = noisy(walk).astype(np.float64)
    with pytest.raises(nrmf.Error, match=r"looks like millimetres: divide by 1000 or pass --units mm"):
        nrmf.denoise(y * 1000, threads=1)
    with pytest.raises(nrmf.Error, match=r"up axis looks like \+Z"):
        nrmf.denoise(np.stack([y[..., 0], -y[..., 2], y[..., 1]], -1), threads=1)
    mm = y * 1000
    metres = mm / 1000
    a = nrmf.denoise(metres, threads=1)["joints"]
    b = nrmf.denoise(mm, units="mm", threads=1)["joints"]
    c = nrmf.denoise(np.stack([metres[..., 0], -metres[..., 2], metres[..., 1]], -1), up="z", threads=1)["joints"]
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)


def test_type_errors_are_one_short_line(walk):
    y = noisy(walk)
    errors = []
    for kw in ({"model": 3}, {"priors": 5}, {"report": 7}):
        with pytest.raises(TypeError) as e:
            nrmf.denoise(y, **kw)
        errors.append(str(e.value))
    with pytest.raises(TypeError) as e:  # pybind11's own, which would list the whole Motion and arrays
        nrmf.inbetween(walk, (30,))
    errors.append(str(e.value))
    for text in errors:
        assert "\n" not in text and len(text) < 300 and "0." not in text, text
    with pytest.raises(ValueError, match="visibility: expected float32 or float64"):
        nrmf.denoise(y, visibility="all")
    with pytest.raises(TypeError, match="rule 'joints' projects a Motion"):
        nrmf.project(walk.rotations[:, 1:], rule="joints")


def test_project_joints_rule_equals_the_command(walk, tmp_path):
    run_cli("project", "--in", WALK, "--rule", "joints", "--out", tmp_path / "p.bvh", "--threads", 1, "--backend", "cpu")
    projected, info = nrmf.project(walk, rule="joints", threads=1)
    assert isinstance(projected, nrmf.Motion) and info["f_final"].shape == (walk.frames,)
    assert (info["f_final"] <= info["f_initial"] + 1e-12).all()
    cli = nrmf.read_bvh(tmp_path / "p.bvh")
    np.testing.assert_allclose(projected.joints(), cli.joints(), atol=2e-5)  # the BVH's printed digits
    # It keeps the joints where they were, as its name says (RMF-Grad's group step moves them).
    assert np.abs(projected.joints() - walk.joints()).max() < 0.01


def test_quaternions_far_from_unit_norm_are_refused(walk):
    m = nrmf.Model.load()
    theta = walk.rotations[:5, 1:]
    with pytest.raises(ValueError, match="norm 0"):
        m.pose(np.zeros_like(theta))
    with pytest.raises(ValueError, match=r"norm 3.*normalise"):
        m.pose(3 * theta)
    np.testing.assert_allclose(m.pose(theta * 1.01), m.pose(theta), atol=0.05)  # near unit: used as given


def test_motion_slicing_len_and_view(walk, tmp_path):
    assert len(walk) == walk.frames
    part = walk[10:40]
    assert isinstance(part, nrmf.Motion) and len(part) == 30 and part.fps == walk.fps
    np.testing.assert_array_equal(part.joints(), walk.joints()[10:40])
    half = walk[::2]
    assert half.fps == walk.fps / 2 and len(half) == (walk.frames + 1) // 2
    with pytest.raises(TypeError, match="slice"):
        walk[3]
    g = nrmf.generate(15, 3, seed=1)
    page = nrmf.view(walk, g["joints"], out=tmp_path / "v.html")
    html = open(page).read()
    assert "motion 3" in html and "motion 4" not in html  # the walk and three generated motions
