#!/usr/bin/python3
"""Where the denoised output's pose f sits (pose f floor): on 8 validation clips (the
middle 90 frames, dealt as the task experiments deal them, 4 cm of noise, seed 0), the mean pose f
of the truth, of nrmf.denoise's output, of the output with the truth's leaf rotations (head,
wrists, feet) and of the truth with the output's leaves. Prints the table.
Usage: experiments/pose_f_leaves.py [DATA_DIR]   (after the build; about ten seconds)
"""
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "build", "python"))
import nrmf  # noqa: E402
from validation_split import bvh_folders, deal, is_validation  # noqa: E402

LEAVES = [10, 11, 15, 20, 21]


def modelled(rot):
    """(T, 22, 4) local rotations -> the pose field's (T, 21, 4) input, w >= 0."""
    q = rot[:, 1:].copy()
    q[q[..., 0] < 0] *= -1
    return q


def main():
    data = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "..", "shared", "data")
    model = nrmf.Model.load()
    per = {k: [p for i, p in enumerate(v) if is_validation(i)] for k, v in bvh_folders(data).items()}
    clips = deal(per, 8, lambda folder, path: (lambda m: m if m.frames >= 90 else None)(nrmf.read_bvh(path)))
    rng = np.random.default_rng(0)
    rows = []
    for m in clips:
        s = (m.frames - 90) // 2
        rot, joints = np.asarray(m.rotations)[s:s + 90], m.joints()[s:s + 90]
        out = np.asarray(nrmf.denoise(joints + rng.normal(0, 0.04, joints.shape), model=model)["motion"].rotations)
        ours_true_leaves, truth_our_leaves = out.copy(), rot.copy()
        ours_true_leaves[:, LEAVES], truth_our_leaves[:, LEAVES] = rot[:, LEAVES], out[:, LEAVES]
        rows.append([model.pose(modelled(x)).mean() for x in (rot, out, ours_true_leaves, truth_our_leaves)])
    mean = np.mean(rows, axis=0)
    print("| truth | output | output with the truth's leaves | truth with the output's leaves |\n|---|---|---|---|")
    print("| %.4f | %.4f | %.4f | %.4f |" % tuple(mean))


if __name__ == "__main__":
    main()
