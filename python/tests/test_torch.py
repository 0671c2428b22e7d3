"""nrmf.torch.FieldPrior: torch.autograd.gradcheck in double, and values and
gradients against the independent pure-PyTorch rebuild of the network (bench/torch_fields.py)."""
import importlib.util
import os

import numpy as np
import pytest

if os.environ.get("CI"):
    import torch  # CI installs python3-torch: its absence is a failure there
else:
    torch = pytest.importorskip("torch")
import h5py

import nrmf
import nrmf.torch
from conftest import SOURCE, random_quats

FPS = 30.0


def torch_network(field, dtype):
    spec = importlib.util.spec_from_file_location("torch_fields", os.path.join(SOURCE, "bench", "torch_fields.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    with h5py.File(nrmf.Model.load().path, "r") as f:
        net = mod.FieldNet(f["fields"][field])
    net = net.to(dtype)
    net.mean, net.scale = net.mean.to(dtype), net.scale.to(dtype)
    return net


def states(rng, n, dtype):
    theta = torch.tensor(random_quats(rng, (n, 21), angle=0.8), dtype=dtype)
    omega = torch.tensor(2.0 * rng.standard_normal((n, 21, 3)), dtype=dtype)
    acc = torch.tensor(20.0 * rng.standard_normal((n, 21, 3)), dtype=dtype)
    return theta, omega, acc


@pytest.mark.parametrize("field, count", [("pose", 1), ("velocity", 2), ("acceleration", 3)])
def test_gradcheck_in_double(field, count):
    prior = nrmf.torch.FieldPrior(field)
    inputs = tuple(t.requires_grad_(True) for t in states(np.random.default_rng(1), 2, torch.float64)[:count])
    assert torch.autograd.gradcheck(prior, inputs, eps=1e-6, atol=1e-6, rtol=1e-4)


@pytest.mark.parametrize("field, count", [("pose", 1), ("velocity", 2), ("acceleration", 3)])
def test_values_and_gradients_match_the_pure_pytorch_network(field, count):
    net = torch_network(field, torch.float64)
    inputs = states(np.random.default_rng(2), 64, torch.float64)[:count]
    scales = [1.0, 1.0 / FPS, 1.0 / FPS**2]

    def reference(*xs):
        return net(torch.cat([x * s for x, s in zip(xs, scales)], dim=-1))

    for dtype, rtol in [(torch.float64, 1e-5), (torch.float32, 1e-3)]:
        ours = [t.detach().to(dtype).requires_grad_(True) for t in inputs]
        theirs = [t.detach().clone().requires_grad_(True) for t in inputs]
        f = nrmf.torch.FieldPrior(field)(*ours)
        g = reference(*theirs)
        assert f.dtype == dtype and f.shape == (64,)
        f.sum().backward()
        g.sum().backward()
        scale = g.detach().abs().clamp_min(1e-2)
        assert ((f.detach().double() - g.detach()).abs() / scale).max() < (1e-5 if dtype == torch.float64 else 1e-4)
        for a, b in zip(ours, theirs):
            per_sample = b.grad.abs().reshape(64, -1).max(dim=1).values.clamp_min(1e-6)
            rel = (a.grad.double() - b.grad).abs().reshape(64, -1).max(dim=1).values / per_sample
            assert rel.max() < rtol, (dtype, rel.max())


def test_only_the_tensors_that_need_it_get_gradients():
    theta, omega, _ = states(np.random.default_rng(3), 4, torch.float32)
    omega.requires_grad_(True)
    f = nrmf.torch.FieldPrior("velocity")(theta, omega)
    f.sum().backward()
    assert theta.grad is None and omega.grad is not None and omega.grad.shape == (4, 21, 3)
    with torch.no_grad():
        assert nrmf.torch.FieldPrior("pose")(theta).requires_grad is False


def test_bad_use_is_a_value_error():
    theta, omega, _ = states(np.random.default_rng(4), 2, torch.float32)
    with pytest.raises(ValueError, match="field must be pose, velocity or acceleration"):
        nrmf.torch.FieldPrior("jerk")
    with pytest.raises(ValueError, match="the velocity field takes 2 tensors, found 1"):
        nrmf.torch.FieldPrior("velocity")(theta)
    with pytest.raises(ValueError, match="share a dtype"):
        nrmf.torch.FieldPrior("velocity")(theta, omega.double())
    with pytest.raises(ValueError, match=r"theta: expected shape \(...,21,4\)"):
        nrmf.torch.FieldPrior("pose")(theta[:, :20])
