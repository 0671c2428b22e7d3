"""nrmf's fields as differentiable PyTorch priors.

`FieldPrior(field)` evaluates one field of an nrmf model on torch tensors; its backward is the C++
input gradient (d f / d q of the quaternions as given, d f / d omega, d f / d a), so a PyTorch
optimisation can add NRMF's distances to its loss:

    prior = nrmf.torch.FieldPrior("pose")
    loss = data_term(theta) + 0.05 * prior(theta).sum()

float32 tensors run on the fast C++ kernels; float64 tensors on the exact float64 reference network
(what torch.autograd.gradcheck needs). Tensors on another device are evaluated on the CPU and the
results moved back. Second derivatives are not available.
"""
import torch as _torch
from torch.autograd.function import once_differentiable as _once_differentiable

import nrmf as _nrmf

__all__ = ["FieldPrior"]

_FIELDS = {"pose": 1, "velocity": 2, "acceleration": 3}


class _FieldFunction(_torch.autograd.Function):
    @staticmethod
    def forward(ctx, model, field, *inputs):
        exact = inputs[0].dtype == _torch.float64
        arrays = [t.detach().to("cpu", inputs[0].dtype).contiguous().numpy() for t in inputs]
        evaluate = getattr(model, field)
        if any(ctx.needs_input_grad[2:]):
            f, *grads = evaluate(*arrays, grad=True, tangent=False, exact=exact)
            ctx.save_for_backward(*[_torch.from_numpy(g).to(inputs[0].device) for g in grads])
        else:
            f = evaluate(*arrays, exact=exact)
        return _torch.from_numpy(f).to(inputs[0].device)

    @staticmethod
    @_once_differentiable
    def backward(ctx, grad_f):
        scale = grad_f[..., None, None]
        return (None, None, *[(g * scale).to(grad_f.dtype) for g in ctx.saved_tensors])


class FieldPrior(_torch.nn.Module):
    """One field of an nrmf model as a module: forward(theta[, omega[, acc]]) -> f (...).

    field: "pose" (theta (..., 21, 4) quaternions (w, x, y, z)), "velocity" (also omega (..., 21, 3)
    rad/s) or "acceleration" (also acc (..., 21, 3) rad/s^2). model: an nrmf.Model (default the
    shipped model on the CPU).
    """

    def __init__(self, field="pose", model=None):
        super().__init__()
        if field not in _FIELDS:
            raise ValueError(f"field must be pose, velocity or acceleration, found '{field}'")
        self.field = field
        self.model = model if model is not None else _nrmf.Model.load()

    def forward(self, theta, *states):
        if len(states) != _FIELDS[self.field] - 1:
            raise ValueError(f"the {self.field} field takes {_FIELDS[self.field]} tensors, found {1 + len(states)}")
        inputs = (theta, *states)
        if any(t.dtype != theta.dtype for t in inputs):
            raise ValueError("theta, omega and acc must share a dtype (float32 or float64)")
        return _FieldFunction.apply(self.model, self.field, *inputs)

    def extra_repr(self):
        return f"field={self.field}, model={self.model.path}"
