#!/usr/bin/python3
"""Hard negatives for the fields: the states the tasks' optimiser writes on *training*
clips, for `nrmf train --task-states`. Per clip (dealt round-robin over the sorted folders, a
random 90-frame window): denoise (4 cm noise) and fit2d (its experiment's protocol: frontal camera,
2 px noise, 10 % dropped, init = truth + 5 cm jitter + 10 cm depth) under each prior set, the
output's states (theta_t, omega_t, a_t) kept every STRIDE-th frame. The optimiser finds where a
field is wrong (results/fields/velocity_target_probe.md); training on those states with their exact
targets teaches the field the regime the tasks live in. No validation clip is read.
Usage: experiments/mine_task_states.py OUT.h5 [--model M.h5] [--clips N] [--stride S] [--seed K]
       [--priors "SET;SET;..."] [--data DIR]   (after the build; about 2.5 s per clip)
"""
import argparse
import os
import sys

import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "build", "python"))
import nrmf  # noqa: E402
from validation_split import bvh_folders, deal, part_of  # noqa: E402
from velocity_target_probe import corrupted  # noqa: E402

W = 90
# The sets the shipped model's chain mined with, named as --priors names them since the rotation
# prior has its own switch ("pose" then carried it). One difference remains: "pose,rotation" now
# smooths the rotation fit over time, which the chain's "pose" set did not (docs/changelog.md).
PRIOR_SETS = (nrmf.PRIORS, "pose,rotation,velocity,acceleration", "pose,rotation", "velocity", "acceleration", "none")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--model", default="")
    ap.add_argument("--clips", type=int, default=240)
    ap.add_argument("--stride", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--priors", default=";".join(PRIOR_SETS), help="prior sets (each a --priors list), ';'-separated")
    ap.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data"))
    ap.add_argument("--split", default="trials", choices=["trials", "disjoint"], help="mine the train part of this split only")
    a = ap.parse_args()
    prior_sets = a.priors.split(";")
    model = nrmf.Model(a.model) if a.model else nrmf.Model.load()
    per = {k: [p for i, p in enumerate(v) if part_of(p, i, a.split) == "train"] for k, v in bvh_folders(a.data).items()}
    rng = np.random.default_rng(a.seed)
    for v in per.values():
        rng.shuffle(v)

    def clip(folder, path):
        try:
            m = nrmf.read_bvh(path)
        except nrmf.Error:
            return None
        return path if m.frames >= W else None

    paths = deal(per, a.clips, clip)
    th_all, om_all, ac_all, task_all = [], [], [], []
    for n, p in enumerate(paths):
        m = nrmf.read_bvh(p)
        s = int(rng.integers(0, m.frames - W + 1))
        g = m.joints()[s:s + W]
        kp, cam, init = corrupted(g, rng)
        noisy = g + rng.normal(0, 0.04, g.shape)
        for task in ("denoise", "fit2d"):
            for priors in prior_sets:
                if task == "denoise":
                    out = nrmf.denoise(noisy, model=model, priors=priors)["motion"]
                else:
                    out = nrmf.fit2d(kp, cam, model=model, init=init, priors=priors)["motion"]
                th, om, ac = nrmf.states(out)
                keep = np.arange(int(rng.integers(0, a.stride)), len(ac), a.stride)
                th_all.append(th[keep]), om_all.append(om[keep]), ac_all.append(ac[keep])
                task_all.append(np.full(len(keep), prior_sets.index(priors) + (len(prior_sets) if task == "fit2d" else 0)))
        if (n + 1) % 20 == 0:
            print("mine_task_states: %d/%d clips" % (n + 1, len(paths)), file=sys.stderr)
    tmp = a.out + ".tmp"
    with h5py.File(tmp, "w") as h:
        h["theta"] = np.concatenate(th_all)
        h["omega"] = np.concatenate(om_all)
        h["acc"] = np.concatenate(ac_all)
        h["task"] = np.concatenate(task_all).astype(np.int32)
        h.attrs["tasks"] = ";".join("denoise:" + p for p in prior_sets) + ";" + ";".join("fit2d:" + p for p in prior_sets)
        h.attrs["command"] = " ".join(["experiments/mine_task_states.py"] + sys.argv[1:])
        h.attrs["model"] = model.path
        h.attrs["clips"] = len(paths)
    os.replace(tmp, a.out)
    print("mine_task_states: %d states from %d training clips -> %s" % (sum(len(x) for x in ac_all), len(paths), a.out))


if __name__ == "__main__":
    main()
