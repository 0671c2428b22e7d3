#!/usr/bin/python3
"""Does the fit fool the velocity field (fit2d's temporal priors)? On 6 validation clips
(the middle 90 frames, dealt as the task experiments deal them; fit2d's protocol: a frontal camera
6 m away, 2 px keypoint noise, 10 % dropped, init = truth + 5 cm jitter + 10 cm per-frame depth,
seed 0), nrmf.fit2d with `--priors none` and with the velocity prior alone. At each output state
(theta_t, omega_t): the velocity field's value and the exact target of docs/field-targets.md (the
16 training poses nearest by d_R, then the least d_omega to their velocities, brute force over the
training split). Writes results/fields/velocity_target_probe.md.
Usage: experiments/velocity_target_probe.py [DATA_DIR]   (after the build; about a minute)
"""
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "build", "python"))
import nrmf  # noqa: E402
from validation_split import bvh_folders, deal, is_validation  # noqa: E402
from result_file import write_result  # noqa: E402

K, FPS, W = 16, 30.0, 90


def training_states(data):
    th, om = [], []
    for folder, paths in bvh_folders(data).items():
        for i, p in enumerate(paths):
            if is_validation(i):
                continue
            try:
                t, w, _ = nrmf.states(nrmf.read_bvh(p))
            except nrmf.Error:
                continue
            th.append(t[:-2]), om.append(w[:-1])
    th = np.concatenate(th)
    return th * np.sign(th[..., :1] + 1e-300), np.concatenate(om)


def exact_target(TH, OM, th, om):
    out = np.empty(len(th))
    for k in range(len(th)):
        d_r = np.arccos(np.abs(np.einsum("njc,jc->nj", TH, th[k])).clip(0, 1)).mean(-1)
        nn = np.argpartition(d_r, K)[:K]
        out[k] = (np.linalg.norm(OM[nn] - om[k], axis=-1).mean(-1) / FPS).min()
    return out


def corrupted(g, rng):
    """experiments/experiment_support.hpp corrupt_for_fit2d, with its camera."""
    centre = g[:, 0].mean(0)
    R = np.diag([1.0, -1.0, -1.0])
    t = -R @ np.array([centre[0], 1.0, centre[2] + 6.0])
    pc = g @ R.T + t
    uv = np.stack([1000 * pc[..., 0] / pc[..., 2] + 500, 1000 * pc[..., 1] / pc[..., 2] + 500], -1)
    conf = (rng.uniform(size=uv.shape[:2] + (1,)) >= 0.1).astype(float)
    kp = np.concatenate([uv + rng.normal(0, 2, uv.shape), conf], -1)
    init = g + rng.normal(0, 0.05, g.shape)
    init[..., 2] += rng.normal(0, 0.1, (len(g), 1))
    cam = {"fx": 1000, "fy": 1000, "cx": 500, "cy": 500, "width": 1000, "height": 1000, "R": R, "t": t}
    return kp, cam, init


def main():
    data = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "..", "shared", "data")
    model = nrmf.Model.load()
    TH, OM = training_states(data)
    per = {k: [p for i, p in enumerate(v) if is_validation(i)] for k, v in bvh_folders(data).items()}
    clips = deal(per, 6, lambda folder, path: (lambda m: m if m.frames >= W else None)(nrmf.read_bvh(path)))
    rng = np.random.default_rng(0)
    rows = {"truth": [], "none": [], "velocity": []}
    for m in clips:
        s = (m.frames - W) // 2
        g = m.joints()[s:s + W]
        kp, cam, init = corrupted(g, rng)
        th, om, _ = nrmf.states(m)
        motions = {"truth": (th[s:s + W - 1], om[s:s + W - 1])}
        for priors in ("none", "velocity"):
            t, w, _ = nrmf.states(nrmf.fit2d(kp, cam, model=model, init=init, priors=priors)["motion"])
            motions[priors] = (t[:-1], w)
        for name, (t, w) in motions.items():
            f, tg = model.velocity(t, w), exact_target(TH, OM, t, w)
            rows[name].append((np.linalg.norm(w, axis=-1).mean(), f.mean(), tg.mean(), np.corrcoef(f, tg)[0, 1]))
    names = {"truth": "the truth (validation, not in D)", "none": "fit2d, `--priors none`", "velocity": "fit2d, velocity prior only"}
    md = ("# Does the fit fool the velocity field?\n\nCommand: `experiments/velocity_target_probe.py`. "
          "%d validation clips (90 frames), fit2d's protocol (results/fit2d); %d training states. Per output state: the velocity "
          "field's value f and the exact target of docs/field-targets.md (K = %d nearest training poses by d_R, then the least "
          "d_omega), means over the clips' states; r: their correlation within a clip, averaged.\n\n"
          "| motion | rotation speed (rad/s) | field f | exact target | r |\n|---|---|---|---|---|\n") % (len(clips), len(TH), K)
    for name, r in rows.items():
        a = np.mean(r, axis=0)
        md += "| %s | %.2f | %.4f | %.4f | %.2f |\n" % (names[name], *a)
    n, v = np.mean(rows["none"], axis=0), np.mean(rows["velocity"], axis=0)
    md += ("\nWith the velocity prior the field's value falls %.4f -> %.4f while the exact target %s %.4f -> %.4f: %s\n" %
           (n[1], v[1], "rises" if v[2] > n[2] else "falls", n[2], v[2],
            "the fit finds states where the network is wrong, not states its target calls plausible." if v[2] > n[2]
            else "the fit moves towards states the target calls plausible."))
    write_result(os.path.join(ROOT, "results", "fields", "velocity_target_probe.md"), md)


if __name__ == "__main__":
    main()
