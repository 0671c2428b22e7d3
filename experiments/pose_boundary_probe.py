#!/usr/bin/python3
"""Where generation's jitter came from (IntegratorOptions::stop_at_pose_boundary): from
a random frame of every 8th training trial of each source folder, a 119-step RMF-Integrator
rollout (nrmf.integrate, alpha 1 and 0.17, with and without the stop at the pose boundary; no
grounding), and the rotations it makes: the effective body-frame velocity Log(theta_t^T
theta_t+1) fps and its change per second, which the pose projection's pull-backs show in and the
integrator's own omega does not. Writes results/generate/pose_boundary_probe.md.
Usage: experiments/pose_boundary_probe.py [DATA_DIR]   (after the build; about half a minute)
"""
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "build", "python"))
import nrmf  # noqa: E402
from validation_split import bvh_folders, is_validation  # noqa: E402
from result_file import write_result  # noqa: E402

FPS, STEPS = 30.0, 119


def effective_velocity(q):
    """Log(q_t^-1 q_t+1) * fps for theta (T, 21, 4) -> (T-1, 21, 3)."""
    a, b = q[:-1], q[1:]
    w1, v1 = a[..., :1], -a[..., 1:]
    w2, v2 = b[..., :1], b[..., 1:]
    w = w1 * w2 - np.sum(v1 * v2, -1, keepdims=True)
    v = w1 * v2 + w2 * v1 + np.cross(v1, v2)
    s = np.where(w < 0, -1.0, 1.0)
    w, v = w * s, v * s
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return 2 * np.arctan2(n, w) / np.maximum(n, 1e-12) * v * FPS


def main():
    data = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("NRMF_DATA", os.path.join(ROOT, "..", "shared", "data"))
    model = nrmf.Model()
    rng = np.random.default_rng(0)
    starts, data_acc, data_speed = [], [], []
    for folder, paths in sorted(bvh_folders(data).items()):
        train = [p for i, p in enumerate(paths) if not is_validation(i)]
        for p in train[::8]:
            try:
                th, om, ac = nrmf.states(nrmf.read_bvh(p))
            except nrmf.Error:
                continue
            if len(om) < 2:
                continue
            t = int(rng.integers(0, len(om) - 1))
            starts.append((th[t], om[t]))
            data_acc.append(np.linalg.norm(ac, axis=-1).mean())
            data_speed.append(np.linalg.norm(om, axis=-1).mean())
    rows = []
    for alpha in (1.0, 0.17):
        for stop in (False, True):
            acc, speed, f = [], [], []
            for th, om in starts:
                r = nrmf.integrate(th, om, STEPS, model=model, alpha=alpha, stop_at_pose_boundary=stop)
                w = effective_velocity(r["theta"])
                acc.append(np.linalg.norm(np.diff(w, axis=0) * FPS, axis=-1).mean())
                speed.append(np.linalg.norm(w, axis=-1).mean())
                f.append(np.mean(r["f_pose"]))
            rows.append((alpha, stop, np.mean(speed), np.mean(acc), np.mean(f)))
    md = ("# Generation's jitter: the stop at the pose boundary\n\n"
          "Command: `experiments/pose_boundary_probe.py`. %d starts (a random frame of every 8th training trial of each source "
          "folder); 119-step rollouts of `nrmf.integrate` from each (no grounding). Effective rotation speed and acceleration: "
          "of Log(theta_t^T theta_t+1) fps, mean over joints and steps. The training trials' own: %.2f rad/s, %.1f rad/s^2.\n\n"
          "| pose step alpha | stop at the pose boundary | rotation speed (rad/s) | rotation acceleration (rad/s^2) | mean pose f |\n"
          "|---|---|---|---|---|\n") % (len(starts), np.mean(data_speed), np.mean(data_acc))
    for alpha, stop, s, a, f in rows:
        md += "| %.2f | %s | %.2f | %.1f | %.4f |\n" % (alpha, "yes" if stop else "no", s, a, f)
    write_result(os.path.join(ROOT, "results", "generate", "pose_boundary_probe.md"), md)


if __name__ == "__main__":
    main()
