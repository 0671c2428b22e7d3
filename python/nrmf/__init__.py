"""nrmf: Neural Riemannian Motion Fields from Python.

The C++ engine of the `nrmf` command as a module: the three fields of a model (pose, velocity,
acceleration) with values and gradients, RMF-Grad (`project`), the RMF-Integrator (`integrate`),
the tasks (`denoise`, `inbetween`, `fit2d`, `generate`) and motion I/O. NumPy arrays go in and
out; every heavy call releases the GIL. Conventions are the README's: metres, seconds, radians,
Y up, 30 fps, quaternions (w, x, y, z), local rotations relative to the parent, perturbations on
the right (plus(R, xi) = R Exp(xi)), omega_t = Log(R_t^T R_{t+1}) fps, a_t = (omega_{t+1} -
omega_t) fps. A wrong array or file raises `nrmf.Error` (a ValueError) with the CLI's words.

`nrmf.torch` (when PyTorch is installed) has the fields as differentiable PyTorch modules.
"""
import json as _json

import numpy as _np

from . import _nrmf
from ._nrmf import Error, Motion, __version__, integrate as _integrate, project as _project

__all__ = ["Error", "Model", "Motion", "project", "integrate", "denoise", "inbetween", "MotionLibrary", "fit2d", "generate",
           "read_bvh", "write_bvh", "write_npz", "convert", "states", "set_threads", "threads", "__version__"]

PRIORS = _nrmf.TASK_PRIORS
INBETWEEN_PRIORS = _nrmf.INBETWEEN_PRIORS


class Model(_nrmf.Model):
    """A model file: three field networks, their skeleton and provenance, on one backend.

    `backend` is "cpu" (the register-tiled kernels), "vulkan" (a Vulkan device; `vk_device` picks
    one by index or name) or "auto" (a GPU when there is one, else the CPU).

    Field calls take arrays batched over any leading shape `...`:
      pose(theta)                       theta (..., 21, 4): the 21 non-root local rotations
      velocity(theta, omega)            omega (..., 21, 3), rad/s
      acceleration(theta, omega, acc)   acc (..., 21, 3), rad/s^2
    and return the distances f (...). With grad=True they return (f, df/dtheta, df/domega, ...):
    by default (tangent=True) df/dtheta is the body-frame gradient (..., 21, 3), d/dxi f(q Exp(xi))
    at 0; with tangent=False it is d f / d q (..., 21, 4) of the quaternion as given (what a
    PyTorch graph over raw quaternions needs). omega and acc gradients are per rad/s and rad/s^2.
    Values are float32 from the fast kernels; exact=True evaluates in float64 with the reference
    network (slow; finite differences and gradcheck).
    """

    def __init__(self, path=None, backend="cpu", vk_device=""):
        super().__init__(path or "", backend, vk_device)

    @classmethod
    def load(cls, path=None, backend="cpu", vk_device=""):
        """The model at `path`, or the shipped model (models/nrmf.h5) when path is None."""
        return cls(path, backend, vk_device)

    @property
    def provenance(self):
        """What the model was trained on and how (the model file's provenance), as a dict."""
        return _json.loads(self.provenance_json)

    def __repr__(self):
        return f"<nrmf.Model {self.path} on {self.backend}>"


_default = {}


def _model(model):
    if model is not None:
        return model
    if "model" not in _default:
        _default["model"] = Model.load()
    return _default["model"]


def set_threads(n):
    """Use n OpenMP threads in every heavy call (the CLI's --threads); 0: adapt to the load."""
    _nrmf.set_threads(int(n))


def threads():
    """The thread count the next heavy call uses."""
    return _nrmf.threads()


def project(theta, omega=None, acc=None, *, model=None, alpha=0.05, eta=0.5, max_iterations=600, tolerance=2e-3, rule="group"):
    """RMF-Grad: the projection onto a field's zero-level set (DESIGN §1).

    theta alone (..., 21, 4): poses move on SO(3)^21 by the exp map (rule "group") or NRDF's
    renormalised step ("nrdf"), alpha * f along each joint's unit gradient (alpha 0.05 and 600
    iterations as `nrmf project`; unlike the command, a state whose f ends higher is returned as projected). With omega (..., 21, 3)
    the velocities are projected given theta; with acc too, the accelerations given both (Newton
    steps damped by eta). Returns (projected, info): info holds per-state arrays iterations,
    f_initial, f_final and converged (a projection that did not converge says so; it does not
    raise).
    """
    return _project(_model(model), theta, omega, acc, alpha=alpha, eta=eta, max_iterations=max_iterations,
                    tolerance=tolerance, rule=rule)


def integrate(theta0, omega0, steps, acc=None, *, model=None, project=True, alpha=1.0, max_iterations=3,
              stop_at_pose_boundary=False):
    """RMF-Integrator: a projected explicit-Euler rollout of `steps` steps from theta0 (21, 4) and
    omega0 (21, 3). acc (steps, 21, 3) proposes each step's acceleration (None: the previous step's
    projected one). project=False is plain re-integration. stop_at_pose_boundary=True takes from
    each joint's velocity its part out of the pose set after every step (what `generate` does).
    Returns a dict with theta (steps+1, 21, 4), omega (steps+1, 21, 3), acc (steps, 21, 3) and
    the per-step field values f_pose, f_velocity, f_acceleration."""
    return _integrate(_model(model), theta0, omega0, int(steps), acc, project=project, alpha=alpha,
                      max_iterations=max_iterations, stop_at_pose_boundary=stop_at_pose_boundary)


def denoise(joints, *, model=None, priors=PRIORS, visibility=None, scene=None):
    """Noisy joints (T, 22, 3) in metres at 30 fps (SMPL-22 order) -> a dict with the clean joints
    (T, 22, 3), the fitted `motion` and `metrics` (the keys of `nrmf denoise --metrics-out`).
    priors: a comma list of pose, rotation, velocity, acceleration, window, or "none". visibility (T, 22) in [0, 1]:
    0 = hidden (those joints may be NaN). scene: a PROX-format SCENE.json (beside SCENE_sdf.npy) the
    body stays out of, as `--scene`."""
    return _nrmf.denoise(_model(model), joints, priors=priors, visibility=visibility, scene=str(scene or ""))


class MotionLibrary(_nrmf.MotionLibrary):
    """Motions that in-betweening's motion matching searches instead of the model's own library,
    as `--library`: a list of Motions or joint arrays (T, 22, 3). Keep one to search it many times:
    each gap shape's search is built on first use and kept. clips and frames count what it holds."""

    def __init__(self, clips):
        super().__init__([x.joints() if hasattr(x, "joints") else x for x in clips])


def inbetween(motion, gap, *, model=None, method="nrmf", priors=INBETWEEN_PRIORS, library=None, library_k=64):
    """Fill frames gap[0] .. gap[1]-1 of a Motion (their values are ignored) by the priors
    (method "nrmf"), SLERP/LERP ("slerp") or holding the last known frame ("hold"). The "library"
    prior is motion matching on the model's motion library; library: your own instead, as
    `--library`, a MotionLibrary or a list of Motions or joint arrays (T, 22, 3) whose library_k
    nearest windows pull the fill. Returns a dict with joints, motion and metrics."""
    if library is not None and not isinstance(library, _nrmf.MotionLibrary):
        library = MotionLibrary(library)
    return _nrmf.inbetween(_model(model), motion, tuple(int(g) for g in gap), method=method, priors=priors, library=library,
                           library_k=int(library_k))


def _camera_text(camera):
    if isinstance(camera, dict):
        return _json.dumps({k: _np.asarray(v).tolist() for k, v in camera.items()})
    return str(camera)


def fit2d(keypoints, camera, *, model=None, init=None, height=0.0, bones=None, priors=PRIORS, scene=None):
    """2-D keypoints (T, 22, 3: u, v, confidence; confidence 0 = missing, may be NaN) and a pinhole
    camera (a CAM.json path or a dict with fx, fy, cx, cy, width, height, R, t) -> 3-D joints.
    init (T, 22, 3): a per-frame 3-D estimate to start from (else a start from the keypoints
    alone); height (metres) or bones (a Motion, or a BVH / model path) fix the body's scale; scene:
    a PROX-format SCENE.json, as `--scene`. Returns a dict with joints, motion, metrics and the
    start joints."""
    return _nrmf.fit2d(_model(model), keypoints, _camera_text(camera), init=init, height=float(height), bones=bones,
                       priors=priors, scene=str(scene or ""))


def generate(frames=120, count=1, *, seed=0, model=None, start=None, sampler="integrator"):
    """Roll out `count` motions of `frames` frames with the RMF-Integrator from random plausible
    states (seed as `nrmf generate --seed`), or from frames of a start Motion; sampler="langevin"
    samples the trajectory field instead, as `--sampler langevin` (sampler="score" the window
    denoiser, as `--sampler score`). Returns a dict with joints
    (count, frames, 22, 3), motions and metrics."""
    return _nrmf.generate(_model(model), frames=int(frames), count=int(count), seed=int(seed), start=start,
                          sampler=str(sampler))


def convert(path, *, skeleton=None, map=None):
    """Any motion nrmf imports (canonical, CMU or Bandai BVH; an AMASS .npz with `skeleton`, its
    body as a BVH or SMPL model .npz; another skeleton with a joint `map` JSON) -> (Motion on the
    canonical body at 30 fps, import report dict), as `nrmf convert`."""
    return _nrmf.convert(str(path), str(skeleton or ""), str(map or ""))


def read_bvh(path, *, map=None):
    """A BVH (canonical, CMU, Bandai, or another skeleton with a joint `map`) as a canonical Motion."""
    return convert(path, map=map)[0]


def write_bvh(motion, path):
    """Writes a Motion as a canonical BVH (atomically)."""
    _nrmf.write_bvh(motion, str(path))


def write_npz(motion, path):
    """Writes a Motion as an AMASS-style .npz (root_orient, pose_body, poses, trans Z-up)."""
    _nrmf.write_npz(motion, str(path))


def states(motion):
    """The motion states of DESIGN §2 for the 21 modelled joints: theta (T, 21, 4), omega (T-1,
    21, 3) rad/s and acc (T-2, 21, 3) rad/s^2."""
    return _nrmf.states(motion)
