"""nrmf.Model's fields, nrmf.project and nrmf.integrate from Python: values against the
CLI's `nrmf score` and the reference network, gradients against finite differences, batching,
bad arrays, threads, the GIL, and the Vulkan backend against the CPU."""
import csv
import os
import threading
import time

import numpy as np
import pytest

import nrmf
from conftest import WALK, exp_quat, qmul, random_quats, run_cli

rng = np.random.default_rng(7)


def walk_states(walk):
    theta, omega, acc = nrmf.states(walk)
    return theta, omega, acc


def test_values_equal_nrmf_score(model, walk, tmp_path):
    run_cli("score", "--in", WALK, "--out", tmp_path / "s.csv", "--backend", "cpu")
    rows = list(csv.DictReader(open(tmp_path / "s.csv")))
    theta, omega, acc = walk_states(walk)
    f_pose = model.pose(theta)
    f_vel = model.velocity(theta[:-1], omega)
    f_acc = model.acceleration(theta[:-2], omega[:-1], acc)
    assert f_pose.dtype == np.float32 and f_pose.shape == (walk.frames,)
    for t, r in enumerate(rows):
        assert float(r["pose"]) == pytest.approx(float(f_pose[t]), rel=1e-5, abs=1e-9)
        if r["velocity"]:
            assert float(r["velocity"]) == pytest.approx(float(f_vel[t]), rel=1e-5, abs=1e-9)
        if r["acceleration"]:
            assert float(r["acceleration"]) == pytest.approx(float(f_acc[t]), rel=1e-5, abs=1e-9)


def test_fast_path_agrees_with_the_exact_reference(model, walk):
    theta, omega, acc = walk_states(walk)
    for f_fast, f_exact in [(model.pose(theta), model.pose(theta, exact=True)),
                            (model.acceleration(theta[:-2], omega[:-1], acc), model.acceleration(theta[:-2], omega[:-1], acc, exact=True))]:
        assert f_exact.dtype == np.float64
        np.testing.assert_allclose(f_fast, f_exact, rtol=1e-4, atol=1e-6)


def test_batched_over_any_leading_shape(model):
    theta = random_quats(rng, (2, 3, 21))
    omega = rng.standard_normal((2, 3, 21, 3))
    f = model.velocity(theta, omega)
    assert f.shape == (2, 3)
    np.testing.assert_array_equal(f.reshape(-1), model.velocity(theta.reshape(6, 21, 4), omega.reshape(6, 21, 3)))
    assert model.pose(random_quats(rng, (21,))).shape == ()
    assert model.pose(np.zeros((0, 21, 4))).shape == (0,)


def test_pose_gradient_is_the_body_frame_derivative(model):
    theta = random_quats(rng, (4, 21), angle=1.0)
    theta[1] *= -1  # the other hemisphere: the same rotations, the same field
    f, g = model.pose(theta, grad=True, exact=True)
    np.testing.assert_allclose(f[1], model.pose(-theta[1], exact=True), rtol=1e-12)
    eps = 1e-6
    for n, j, k in [(0, 0, 0), (1, 5, 1), (2, 20, 2), (3, 11, 0)]:
        xi = np.zeros(3)
        xi[k] = eps
        plus, minus = theta[n].copy(), theta[n].copy()
        plus[j] = qmul(theta[n, j], exp_quat(xi))
        minus[j] = qmul(theta[n, j], exp_quat(-xi))
        fd = (model.pose(plus, exact=True) - model.pose(minus, exact=True)) / (2 * eps)
        assert g[n, j, k] == pytest.approx(fd, rel=1e-5, abs=1e-7)


def test_quaternion_gradient_is_the_euclidean_derivative(model):
    theta = random_quats(rng, (2, 21), angle=1.0)
    theta[0] *= -1
    f, g = model.pose(theta, grad=True, tangent=False, exact=True)
    assert g.shape == (2, 21, 4)
    eps = 1e-6
    for n, j, c in [(0, 3, 0), (0, 7, 2), (1, 14, 3)]:
        plus, minus = theta[n].copy(), theta[n].copy()
        plus[j, c] += eps
        minus[j, c] -= eps
        fd = (model.pose(plus, exact=True) - model.pose(minus, exact=True)) / (2 * eps)
        assert g[n, j, c] == pytest.approx(fd, rel=1e-5, abs=1e-7)


def test_motion_field_gradients_by_finite_differences(model, walk):
    theta, omega, acc = walk_states(walk)
    th, om, ac = theta[10:12], omega[10:12], acc[10:12]
    f, g_th, g_om, g_ac = model.acceleration(th, om, ac, grad=True, exact=True)
    eps = 1e-5
    for name, arr, g in [("omega", om, g_om), ("acc", ac, g_ac)]:
        for n, j, k in [(0, 2, 0), (1, 17, 2)]:
            plus, minus = arr.copy(), arr.copy()
            plus[n, j, k] += eps
            minus[n, j, k] -= eps
            args_p = (th, plus, ac) if name == "omega" else (th, om, plus)
            args_m = (th, minus, ac) if name == "omega" else (th, om, minus)
            fd = (model.acceleration(*args_p, exact=True)[n] - model.acceleration(*args_m, exact=True)[n]) / (2 * eps)
            assert g[n, j, k] == pytest.approx(fd, rel=1e-4, abs=1e-8), name
    # The fast path's float32 gradients point the same way.
    _, g_fast, _, _ = model.acceleration(th, om, ac, grad=True)
    np.testing.assert_allclose(g_fast, g_th, rtol=1e-2, atol=1e-3 * np.abs(g_th).max())


@pytest.mark.parametrize("bad, words", [
    (np.zeros((3, 22, 4)), "theta: expected shape (...,21,4), found (3,22,4)"),
    (np.zeros((3, 21, 4), dtype=np.int64), "theta: expected float32 or float64, found int64"),
    (None, "theta: expected an array, found None"),
])
def test_bad_theta_is_a_value_error(model, bad, words):
    with pytest.raises(ValueError) as e:
        model.pose(bad)
    assert str(e.value) == words


def test_bad_states_name_the_array_and_place(model):
    theta = random_quats(rng, (3, 21))
    theta[1, 4, 2] = np.nan
    with pytest.raises(ValueError, match=r"theta: value at \[1,4,2\] .*is NaN"):
        model.pose(theta)
    with pytest.raises(ValueError, match=r"omega: expected shape \(3,21,3\), found \(2,21,3\)"):
        model.velocity(random_quats(rng, (3, 21)), np.zeros((2, 21, 3)))
    with pytest.raises(ValueError, match="omega: expected the dtype of theta"):
        model.velocity(random_quats(rng, (3, 21)).astype(np.float32), np.zeros((3, 21, 3)))
    with pytest.raises(nrmf.Error, match="no model at"):
        nrmf.Model.load("/nonexistent/model.h5")


def test_non_contiguous_and_float32_inputs(model):
    theta = random_quats(rng, (6, 21))
    np.testing.assert_array_equal(model.pose(theta[::2]), model.pose(np.ascontiguousarray(theta[::2])))
    np.testing.assert_allclose(model.pose(theta.astype(np.float32)), model.pose(theta), rtol=1e-5, atol=1e-7)


def test_threads_do_not_change_results(model, walk):
    theta, omega, acc = walk_states(walk)
    try:
        nrmf.set_threads(1)
        assert nrmf.threads() == 1
        one = model.acceleration(theta[:-2], omega[:-1], acc, grad=True)
        nrmf.set_threads(2)
        two = model.acceleration(theta[:-2], omega[:-1], acc, grad=True)
    finally:
        nrmf.set_threads(0)
    for a, b in zip(one, two):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError):
        nrmf.set_threads(-1)


def test_heavy_calls_release_the_gil(model):
    """A Python thread keeps running while another waits on a long field call."""
    theta = random_quats(rng, (20000, 21))
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    t0 = time.perf_counter()
    for _ in range(3):
        model.pose(theta, grad=True, exact=True)
    t1 = time.perf_counter()
    done.set()
    t.join()
    inside = [x for x in ticks if t0 < x < t1]
    assert t1 - t0 > 0.05 and len(inside) >= 10, (t1 - t0, len(inside))


def test_project_poses_reaches_the_zero_level_set(model):
    theta = random_quats(rng, (16, 21), angle=1.2)
    f0 = model.pose(theta)
    proj, info = nrmf.project(theta, model=model, alpha=0.25, max_iterations=30)
    assert proj.shape == (16, 21, 4) and info["converged"].dtype == bool
    np.testing.assert_allclose(np.linalg.norm(proj, axis=-1), 1.0, atol=1e-12)
    f1 = model.pose(proj)
    assert np.all(f1 < f0) and np.median(f1) < 0.1 * np.median(f0)
    np.testing.assert_allclose(info["f_initial"], f0, rtol=1e-5)
    np.testing.assert_allclose(info["f_final"], f1, rtol=1e-4, atol=1e-6)
    assert np.array_equal(info["converged"], info["f_final"] <= 2e-3)
    none, info0 = nrmf.project(theta, model=model, max_iterations=0)
    np.testing.assert_allclose(none, theta / np.linalg.norm(theta, axis=-1, keepdims=True), atol=1e-12)
    assert not info0["iterations"].any()


def test_project_equals_nrmf_project(model, walk, tmp_path):
    run_cli("project", "--in", WALK, "--out", tmp_path / "p.bvh", "--backend", "cpu")
    cli = nrmf.read_bvh(tmp_path / "p.bvh")
    theta, _, _ = walk_states(walk)
    proj, info = nrmf.project(theta, model=model)
    # The command keeps the input pose of a frame whose projection ended higher than it started.
    kept = info["f_final"] > info["f_initial"]
    expected = np.where(kept[:, None, None], theta, proj)
    diff = np.abs(np.abs(np.sum(cli.rotations[:, 1:] * expected, axis=-1)) - 1)
    assert diff.max() < 1e-8


def test_project_motion_states(model, walk):
    theta, omega, acc = walk_states(walk)
    noisy = omega + 2.0 * rng.standard_normal(omega.shape)
    w, info = nrmf.project(theta[:-1], noisy, model=model)
    assert w.shape == omega.shape
    assert np.median(model.velocity(theta[:-1], w)) < np.median(model.velocity(theta[:-1], noisy))
    a, _ = nrmf.project(theta[:-2], omega[:-1], acc + 20 * rng.standard_normal(acc.shape), model=model)
    assert a.shape == acc.shape
    with pytest.raises(ValueError, match="rule must be group or nrdf"):
        nrmf.project(theta, model=model, rule="newton")


def test_integrate_without_projection_reintegrates_the_motion(model, walk):
    theta, omega, acc = walk_states(walk)
    steps = 40
    r = nrmf.integrate(theta[0], omega[0], steps, acc[:steps], model=model, project=False)
    assert r["theta"].shape == (steps + 1, 21, 4) and r["acc"].shape == (steps, 21, 3)
    dots = np.abs(np.sum(r["theta"] * theta[:steps + 1], axis=-1))
    assert np.abs(dots - 1).max() < 1e-9
    np.testing.assert_allclose(r["omega"][:steps], omega[:steps], atol=1e-9)
    projected = nrmf.integrate(theta[0], omega[0], steps, model=model)
    assert projected["f_pose"].shape == (steps,) and np.all(np.isfinite(projected["f_pose"]))
    with pytest.raises(ValueError, match=r"acc: expected shape \(40,21,3\)"):
        nrmf.integrate(theta[0], omega[0], steps, acc[:10], model=model)


def test_integrate_stop_at_pose_boundary_slows_no_joint_into_the_set(model, walk):
    # Every joint's velocity after a stopped step may only lose speed, and the rollout stays nearer
    # the pose set than the same one without the stop.
    theta, omega, _ = walk_states(walk)
    steps = 60
    fast = omega[10] * 3
    plain = nrmf.integrate(theta[10], fast, steps, model=model)
    stopped = nrmf.integrate(theta[10], fast, steps, model=model, stop_at_pose_boundary=True)
    assert np.mean(stopped["f_pose"]) < np.mean(plain["f_pose"])
    first = nrmf.integrate(theta[10], fast, 1, model=model)
    first_stopped = nrmf.integrate(theta[10], fast, 1, model=model, stop_at_pose_boundary=True)
    np.testing.assert_allclose(first_stopped["theta"], first["theta"], atol=1e-12)
    assert np.all(np.linalg.norm(first_stopped["omega"][1], axis=-1) <= np.linalg.norm(first["omega"][1], axis=-1) + 1e-12)


def vulkan_or_skip():
    try:
        return nrmf.Model.load(backend="vulkan")
    except nrmf.Error as e:
        if os.environ.get("CI"):
            raise  # CI has lavapipe: a missing device is a failure there
        pytest.skip(f"no Vulkan device: {e}")


def test_vulkan_backend_matches_the_cpu(model, walk):
    vk = vulkan_or_skip()
    assert vk.backend == "vulkan"
    theta, omega, acc = walk_states(walk)
    np.testing.assert_allclose(vk.pose(theta), model.pose(theta), rtol=1e-4, atol=1e-6)
    f_vk, g_vk, _, _ = vk.acceleration(theta[:-2], omega[:-1], acc, grad=True)
    f_cpu, g_cpu, _, _ = model.acceleration(theta[:-2], omega[:-1], acc, grad=True)
    np.testing.assert_allclose(f_vk, f_cpu, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(g_vk, g_cpu, rtol=1e-3, atol=1e-4 * np.abs(g_cpu).max())


def test_fast_path_sees_both_hemispheres_as_one_rotation(model):
    """float32 poses with w >= 0 are the field's input as they are; any w < 0 takes the converted
    path: both give the same values, and d f / d q flips with q."""
    theta = random_quats(rng, (64, 21), angle=1.0).astype(np.float32)
    flipped = theta.copy()
    flipped[::3, 4] *= -1
    f, g = model.pose(theta, grad=True, tangent=False)
    f2, g2 = model.pose(flipped, grad=True, tangent=False)
    np.testing.assert_array_equal(f, f2)
    sign = np.where(flipped[..., :1] < 0, -1, 1)
    np.testing.assert_array_equal(g2, sign * g)
    _, b = model.pose(theta, grad=True)
    _, b2 = model.pose(flipped, grad=True)
    np.testing.assert_allclose(b2, b, rtol=1e-6, atol=1e-6 * np.abs(b).max())
