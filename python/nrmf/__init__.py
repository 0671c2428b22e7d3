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
import os as _os

import numpy as _np

from . import _nrmf
from ._nrmf import Error, Motion, __version__, integrate as _integrate, project as _project

__all__ = ["Error", "Model", "Motion", "project", "integrate", "denoise", "inbetween", "MotionLibrary", "fit2d", "generate",
           "read_bvh", "write_bvh", "write_npz", "convert", "states", "view", "set_threads", "threads", "body_faces", "__version__"]

PRIORS = _nrmf.TASK_PRIORS
INBETWEEN_PRIORS = _nrmf.INBETWEEN_PRIORS


def _shipped_model():
    """The shipped model: the copy `pip install .` put beside the package, else the source tree's
    models/nrmf.h5 (the engine's default, "")."""
    here = _os.path.join(_os.path.dirname(_os.path.abspath(__file__)), "nrmf.h5")
    return here if _os.path.exists(here) else ""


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
        super().__init__(_os.fspath(path) if path else _shipped_model(), backend, vk_device)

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


_models = {}


def _model(model, backend=None, vk_device="", fn="task"):
    """The model a call runs: None (the shipped model), a model file path, or an nrmf.Model;
    backend ("cpu", "vulkan", "auto") picks the device a path or the shipped model is opened on."""
    if isinstance(model, _nrmf.Model):
        if backend not in (None, "auto", model.backend):
            raise ValueError(f"nrmf.{fn}: the model is open on {model.backend}; backend={backend!r} needs "
                             f"nrmf.Model(path, backend={backend!r})")
        return model
    if model is not None and not isinstance(model, (str, _os.PathLike)):
        raise TypeError(f"nrmf.{fn}: model must be None, a model file path or an nrmf.Model, not {type(model).__name__}")
    path = None if model is None else _os.fspath(model)
    if path is not None and not _os.path.exists(path):
        raise Error(f"no model at '{path}' (train one with: nrmf train --out {path})")
    key = (path, _os.path.getmtime(path) if path else 0, backend or "cpu", vk_device)
    if key not in _models:
        _models[key] = Model.load(path, backend or "cpu", vk_device)
    return _models[key]


def set_threads(n):
    """Use n OpenMP threads in every heavy call (the CLI's --threads); 0: adapt to the load."""
    _nrmf.set_threads(int(n))


def threads():
    """The thread count the next heavy call uses."""
    return _nrmf.threads()


class _Threads:
    """threads=N of one call: the CLI's --threads for that call, the setting restored after it."""

    def __init__(self, n):
        self.n = n

    def __enter__(self):
        if self.n is not None:
            self.before = _nrmf.requested_threads()
            _nrmf.set_threads(int(self.n))

    def __exit__(self, *exc):
        if self.n is not None:
            _nrmf.set_threads(self.before)


def _priors(priors, fn):
    """priors as a comma list ("pose,velocity"), a list of names, or "none"."""
    if isinstance(priors, str):
        return priors
    if isinstance(priors, (list, tuple, set, frozenset)) and all(isinstance(p, str) for p in priors):
        return ",".join(priors) if priors else "none"
    raise TypeError(f"nrmf.{fn}: priors must be a comma list or a list of prior names, not {type(priors).__name__}")


def _report_dir(report, fn):
    """report: None or a folder path, checked before any work as the CLI's --report is."""
    if report is None:
        return ""
    if not isinstance(report, (str, _os.PathLike)):
        raise TypeError(f"nrmf.{fn}: report must be a folder path, not {type(report).__name__}")
    path = _os.fspath(report)
    if _os.path.exists(path) and not _os.path.isdir(path):
        raise Error(f"--report: '{path}' exists and is not a folder (the report is a folder of pages)")
    parent = _os.path.dirname(path)
    if parent and not _os.path.isdir(parent):
        raise Error(f"output directory '{parent}' does not exist")
    return path


def _truth(truth):
    """truth: None, a joints array (T, 22, 3), a Motion, or a .npy / BVH path (the CLI's --truth)."""
    if isinstance(truth, (str, _os.PathLike)):
        path = _os.fspath(truth)
        return read_bvh(path) if path.lower().endswith(".bvh") else _np.load(path)
    return truth


def _call(fn, f, *args, **kw):
    """Calls the engine; pybind11's TypeError lists every argument (whole arrays) and is replaced by
    one line naming what was given."""
    try:
        return f(*args, **kw)
    except TypeError as e:
        first = str(e).splitlines()[0] if str(e) else "incompatible arguments"
        given = ", ".join(f"{k}={type(v).__name__}" for k, v in kw.items())
        raise TypeError(f"nrmf.{fn}: {first.split(': ', 1)[-1]} ({given})") from None


def _command(fn, **kw):
    shown = ", ".join(f"{k}={v!r}" for k, v in kw.items() if isinstance(v, (str, int, float, bool)) and v not in ("", None))
    return f"nrmf.{fn}({shown}) from Python"


def project(theta, omega=None, acc=None, *, model=None, alpha=0.05, eta=0.5, max_iterations=None, tolerance=2e-3, rule="group",
            backend=None, threads=None):
    """RMF-Grad: the projection onto a field's zero-level set (DESIGN §1).

    theta alone (..., 21, 4): poses move on SO(3)^21 by the exp map (rule "group") or NRDF's
    renormalised step ("nrdf"), alpha * f along each joint's unit gradient (alpha 0.05 and 600
    iterations as `nrmf project`; unlike the command, a state whose f ends higher is returned as projected). With omega (..., 21, 3)
    the velocities are projected given theta; with acc too, the accelerations given both (Newton
    steps damped by eta). Returns (projected, info): info holds per-state arrays iterations,
    f_initial, f_final and converged (a projection that did not converge says so; it does not
    raise). rule "joints" (`nrmf project --rule joints`) takes a Motion instead of theta and
    returns (projected Motion, info): the pose change that moves its joints least, 30 steps by
    default. max_iterations None: 600, or 30 for "joints".
    """
    m = _model(model, backend, fn="project")
    with _Threads(threads):
        if rule == "joints":
            if not isinstance(theta, Motion):
                raise TypeError(f"nrmf.project: rule 'joints' projects a Motion (it needs the skeleton), not {type(theta).__name__}")
            return _nrmf.project_joints(m, theta, max_iterations=30 if max_iterations is None else int(max_iterations),
                                        tolerance=tolerance)
        return _call("project", _project, m, theta, omega, acc, alpha=alpha, eta=eta,
                     max_iterations=600 if max_iterations is None else int(max_iterations), tolerance=tolerance, rule=rule)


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


def denoise(joints, *, model=None, priors=PRIORS, visibility=None, scene=None, units=None, up=None, truth=None, report=None,
            seed=None, threads=None, backend=None, keep_scale=False):
    """Noisy joints (T, 22, 3) at 30 fps (SMPL-22 order) -> a dict with the clean joints (T, 22, 3),
    the fitted `motion` and `metrics` (the keys of `nrmf denoise --metrics-out`), as `nrmf denoise`.
    joints may be a Motion (read_bvh of a rig): its bones are held, as `--in rig.bvh`.
    priors: a comma list or a list of pose, rotation, velocity, acceleration, window, trajectory,
    score, or "none". visibility (T, 22) in [0, 1]: 0 = hidden (those joints may be NaN). scene: a
    PROX-format SCENE.json (beside SCENE_sdf.npy), as `--scene`. units ("mm", "cm", "in", "ft") and
    up ("z", "-y", ...) convert the joints to metres and Y up, as `--units`/`--up`; without them a
    body that is not a human in metres with Y up is refused, naming the cause. truth (an array, a
    Motion or a .npy/BVH path) scores input and result (metrics["truth"]), report (a folder) writes
    the command's report there. model: None (the shipped one), a path or a Model; backend and
    threads as the CLI's (threads for this call only); seed is accepted as the CLI's (denoising
    draws nothing). keep_scale: optimise at the body's own size, as `--keep-scale` (by default the
    clip is scaled to the training subjects' size and back)."""
    m = _model(model, backend, fn="denoise")
    out = _report_dir(report, "denoise")
    with _Threads(threads):
        return _call("denoise", _nrmf.denoise, m, joints, priors=_priors(priors, "denoise"), visibility=visibility,
                     scene=str(scene or ""), units=str(units or ""), up=str(up or ""), truth=_truth(truth), report=out,
                     command=_command("denoise", priors=_priors(priors, "denoise"), units=units, up=up), keep_scale=bool(keep_scale))


class MotionLibrary(_nrmf.MotionLibrary):
    """Motions that in-betweening's motion matching searches instead of the model's own library,
    as `--library`: a list of Motions or joint arrays (T, 22, 3). Keep one to search it many times:
    each gap shape's search is built on first use and kept. clips and frames count what it holds."""

    def __init__(self, clips):
        super().__init__([x.joints() if hasattr(x, "joints") else x for x in clips])


def inbetween(motion, gap, *, model=None, method="nrmf", priors=INBETWEEN_PRIORS, library=None, library_k=64, truth=None,
              report=None, seed=None, threads=None, backend=None):
    """Fill frames gap[0] .. gap[1]-1 of a Motion (their values are ignored) by the priors
    (method "nrmf"), SLERP/LERP ("slerp") or holding the last known frame ("hold"), as `nrmf
    inbetween`. The "library" prior is motion matching on the model's motion library; library:
    your own instead, as `--library`, a MotionLibrary or a list of Motions or joint arrays (T, 22,
    3) whose library_k nearest windows pull the fill. truth, report, model, backend, threads and
    seed as for denoise. Returns a dict with joints, motion and metrics."""
    if library is not None and not isinstance(library, _nrmf.MotionLibrary):
        library = MotionLibrary(library)
    m = _model(model, backend, fn="inbetween")
    out = _report_dir(report, "inbetween")
    with _Threads(threads):
        return _call("inbetween", _nrmf.inbetween, m, motion, tuple(int(g) for g in gap), method=method,
                     priors=_priors(priors, "inbetween"), library=library, library_k=int(library_k), truth=_truth(truth),
                     report=out, command=_command("inbetween", method=method, priors=_priors(priors, "inbetween")))


def _camera_text(camera):
    if isinstance(camera, dict):
        return _json.dumps({k: _np.asarray(v).tolist() for k, v in camera.items()})
    return str(camera)


def fit2d(keypoints, camera, *, model=None, init=None, height=0.0, bones=None, priors=PRIORS, scene=None, units=None, up=None,
          truth=None, report=None, seed=None, threads=None, backend=None, keypoint_format="auto"):
    """2-D keypoints (T, K, 3: u, v, confidence; confidence 0 = missing, may be NaN; or (T, K, 2)
    with confidence 1; K as keypoint_format says, as `--keypoint-format`: "auto" by K, "canonical"
    22, "body25", "coco18", "coco17") and a pinhole
    camera (a CAM.json path or a dict with fx, fy, cx, cy, width, height, R, t) -> 3-D joints, as
    `nrmf fit2d`. init (T, 22, 3): a per-frame 3-D estimate to start from (else a start from the
    keypoints alone; units and up convert it); height (metres) or bones (a Motion, or a BVH / model
    path) fix the body's scale; scene: a PROX-format SCENE.json, as `--scene`. truth, report,
    model, backend, threads and seed as for denoise. Returns a dict with joints, motion, metrics
    and the start joints."""
    m = _model(model, backend, fn="fit2d")
    out = _report_dir(report, "fit2d")
    with _Threads(threads):
        return _call("fit2d", _nrmf.fit2d, m, keypoints, _camera_text(camera), init=init, height=float(height), bones=bones,
                     priors=_priors(priors, "fit2d"), scene=str(scene or ""), units=str(units or ""), up=str(up or ""),
                     truth=_truth(truth), report=out, command=_command("fit2d", priors=_priors(priors, "fit2d")),
                     keypoint_format=str(keypoint_format))


def generate(frames=120, count=1, *, seed=None, model=None, start=None, sampler="integrator", report=None, threads=None, backend=None):
    """Roll out `count` motions of `frames` frames with the RMF-Integrator from random plausible
    states (seed as `nrmf generate --seed`; None draws one, as the command does, and
    metrics["seed"] says which), or from frames of a start Motion; sampler="langevin"
    samples the trajectory field instead, as `--sampler langevin` (sampler="score" the window
    denoiser, as `--sampler score`). report (a folder): its view.html shows every motion, as
    `--report`. Returns a dict with joints (count, frames, 22, 3), motions and metrics."""
    m = _model(model, backend, fn="generate")
    out = _report_dir(report, "generate")
    if seed is None:
        seed = int.from_bytes(_os.urandom(4), "little") % 1000000007
    with _Threads(threads):
        r = _call("generate", _nrmf.generate, m, frames=int(frames), count=int(count), seed=int(seed), start=start,
                  sampler=str(sampler))
    r["metrics"]["seed"] = int(seed)
    if out:
        _os.makedirs(out, exist_ok=True)
        view(*r["motions"], out=_os.path.join(out, "view.html"), title="nrmf generate")
    return r


def view(*motions, out, names=None, title="nrmf view", overlay=False):
    """The viewer page of `nrmf view` (one offline HTML file) for Motions (bone axes drawn too) and
    joint arrays (T, 22, 3), or generate's (K, T, 22, 3) as K motions; side by side unless overlay.
    Cut to the shortest. Returns the path written."""
    items = []
    for x in motions:
        if not isinstance(x, Motion) and _np.ndim(x) == 4:
            items.extend(_np.asarray(x))
        else:
            items.append(x)
    names = list(names) if names is not None else [f"motion {k}" for k in range(len(items))]
    _call("view", _nrmf.write_view, _os.fspath(out), items, names=names, title=str(title), overlay=bool(overlay))
    return _os.fspath(out)


def convert(path, *, skeleton=None, map=None):
    """Any motion nrmf imports (canonical, CMU or Bandai BVH; an AMASS .npz with `skeleton`, its
    body as a BVH or SMPL model .npz; another skeleton with a joint `map` JSON) -> (Motion on the
    canonical body at 30 fps, import report dict), as `nrmf convert`."""
    return _nrmf.convert(str(path), str(skeleton or ""), str(map or ""))


def read_bvh(path, *, map=None):
    """A BVH (canonical, CMU, Bandai, or another skeleton with a joint `map`) as a canonical Motion."""
    return convert(path, map=map)[0]


def write_bvh(motion, path, *, rig=None, map=None, own=False):
    """Writes a Motion as a canonical BVH (atomically), or with rig (a BVH path, through `map` for
    another skeleton) on that file's own rig, as the commands' `--out OUT.bvh`: its joints,
    channels and frame rate, unmapped joints kept. own=True: the motion is one of its own
    (generated, fitted), not that file's clip changed (denoised, in-betweened)."""
    _call("write_bvh", _nrmf.write_bvh, motion, _os.fspath(path), rig=_os.fspath(rig) if rig else "", map=_os.fspath(map) if map else "",
          own=bool(own))


def write_npz(motion, path):
    """Writes a Motion as an AMASS-style .npz (root_orient, pose_body, poses, trans Z-up)."""
    _nrmf.write_npz(motion, str(path))


def states(motion):
    """The motion states of DESIGN §2 for the 21 modelled joints: theta (T, 21, 4), omega (T-1,
    21, 3) rad/s and acc (T-2, 21, 3) rad/s^2."""
    return _nrmf.states(motion)


def _motion_len(self):
    return self.frames


def _motion_getitem(self, index):
    """motion[a:b] (and a step: the frame rate follows) is a Motion of those frames."""
    if not isinstance(index, slice):
        raise TypeError(f"nrmf.Motion: index with a slice of frames (motion[10:40]; one frame is motion[t:t+1]), "
                        f"not {type(index).__name__}")
    step = index.step or 1
    return Motion(self.root[index], self.rotations[index], self.offsets, fps=self.fps / abs(step))


def _motion_vertices(self, body, betas=None):
    """(frames, V, 3) vertices of an SMPL-family body model .npz (SMPL, SMPL+H, SMPL-X with the
    keys the model sites ship) skinned by this motion's rotations as smplx's lbs() does, the pelvis
    where the motion has it; betas shape the body (None: its template). Joints past the body's 22
    (hands, jaw, eyes) stay at rest."""
    return _call("vertices", self._vertices, str(body), [float(b) for b in (betas if betas is not None else [])])


def body_faces(body):
    """(F, 3) triangle vertex indices of an SMPL-family body model .npz (with Motion.vertices: a mesh)."""
    return _call("body_faces", _nrmf._body_faces, str(body))


Motion.vertices = _motion_vertices
Motion.__len__ = _motion_len
Motion.__getitem__ = _motion_getitem
