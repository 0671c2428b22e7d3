#!/usr/bin/python3
"""How the denoiser's priors take a body of another size: the disjoint split's held-out CMU subject
06 (test part), its trials' middle 90 frames as joints, scaled about the origin (floor kept) by
each factor, 4 cm noise (seed 1), denoised by `nrmf denoise` with the default priors, the window
Gaussian alone and no prior; MPJPE against the scaled truth. The windowed priors model joint
positions in metres, so a body larger than the training subjects reads as unlike them.

Usage: experiments/body_scale_probe.py [OUT.md]   (needs build/nrmf and ../shared/data)
"""
import glob
import os
import re
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from result_file import write_result  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NRMF = os.path.join(ROOT, "build", "nrmf")
DATA = os.environ.get("NRMF_DATA", os.path.join(ROOT, "..", "shared", "data"))
SCALES = [0.85, 0.92, 1.0, 1.08, 1.15, 1.25]
ROWS = [("default priors", []), ("--priors window", ["--priors", "window"]), ("--priors none", ["--priors", "none"])]


def mpjpe(args, noisy, truth, tmp):
    out = subprocess.run([NRMF, "denoise", "--in", noisy, "--truth", truth, "--out", os.path.join(tmp, "d.npy"), "--quiet"] + args,
                         check=True, capture_output=True, text=True).stderr
    return float(re.search(r"MPJPE [0-9.]+ -> ([0-9.]+) mm", out).group(1))


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "results", "denoise", "body_scale_probe.md")
    trials = sorted(glob.glob(os.path.join(DATA, "cmu", "06_*.bvh")))[:4]
    if not trials:
        raise SystemExit("body_scale_probe: no cmu/06_*.bvh under " + DATA)
    sums = {(r, s): 0.0 for r, _ in ROWS for s in SCALES}
    heights = []
    with tempfile.TemporaryDirectory() as tmp:
        for t in trials:
            joints = os.path.join(tmp, "j.npy")
            subprocess.run([NRMF, "convert", "--in", t, "--out", os.path.join(tmp, "c.bvh"), "--joints", joints], check=True,
                           capture_output=True)
            x = np.load(joints)
            m = max(0, (len(x) - 90) // 2)
            x = x[m:m + 90]
            heights.append(float(np.median(x[:, 15, 1] - np.minimum(x[:, 7, 1], x[:, 8, 1]))))
            for s in SCALES:
                truth, noisy = os.path.join(tmp, "t.npy"), os.path.join(tmp, "n.npy")
                np.save(truth, x * s)
                np.save(noisy, x * s + np.random.default_rng(1).normal(0, 0.04, x.shape))
                for r, args in ROWS:
                    sums[(r, s)] += mpjpe(args, noisy, truth, tmp) / len(trials)
    lines = ["# Denoising a body of another size", "",
             f"Command: `experiments/body_scale_probe.py`. {len(trials)} trials of CMU subject 06 (the disjoint split's held-out "
             f"subject; middle 90 frames; its head-to-ankle height {np.mean(heights):.2f} m at scale 1), joints scaled about the origin, "
             "N(0, 4 cm), seed 1; mean MPJPE (mm) of `nrmf denoise` with the shipped model.", "",
             "| scale | " + " | ".join(r for r, _ in ROWS) + " |", "|---" * (len(ROWS) + 1) + "|"]
    for s in SCALES:
        lines.append(f"| {s:.2f} | " + " | ".join(f"{sums[(r, s)]:.2f}" for r, _ in ROWS) + " |")
    write_result(out, "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
