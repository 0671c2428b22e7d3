#!/usr/bin/python3
"""How the denoiser's priors take a body of another size: CMU trials' middle 90 frames as joints,
scaled about the origin (floor kept) by each factor, 4 cm noise (seed 1), denoised by `nrmf
denoise` with the default priors (the clip scaled to the training subjects' size and back), the
same at the body's own size (`--keep-scale`), the window Gaussian alone and no prior; MPJPE against
the scaled truth. Two sets: the disjoint split's tuning part (one trial of each of four training
subjects: where the choice is made) and its held-out subject 06 (reported).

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
ROWS = [("default priors", []), ("default, --keep-scale", ["--keep-scale"]), ("--priors window", ["--priors", "window"]),
        ("--priors none", ["--priors", "none"])]


def mpjpe(args, noisy, truth, tmp):
    out = subprocess.run([NRMF, "denoise", "--in", noisy, "--truth", truth, "--out", os.path.join(tmp, "d.npy"), "--quiet"] + args,
                         check=True, capture_output=True, text=True).stderr
    return float(re.search(r"MPJPE [0-9.]+ -> ([0-9.]+) mm", out).group(1))


def tune_trials():
    """The tuning part's CMU trials (k % 8 == 3 within the folder, subject 06 out), one per subject."""
    files = sorted(glob.glob(os.path.join(DATA, "cmu", "*.bvh")))
    out, seen = [], set()
    for k, f in enumerate(files):
        subject = os.path.basename(f).split("_")[0]
        if k % 8 == 3 and subject != "06" and subject != "01" and subject not in seen:
            out.append(f)
            seen.add(subject)
    return out[:4]


def probe(trials, tmp):
    sums = {(r, s): 0.0 for r, _ in ROWS for s in SCALES}
    heights = []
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
    return sums, heights


def table(name, trials, sums, heights):
    lines = [f"## {name}", "", "Trials: " + ", ".join(os.path.basename(t) for t in trials) +
             f"; head-to-ankle height at scale 1: {np.mean(heights):.2f} m.", "",
             "| scale | " + " | ".join(r for r, _ in ROWS) + " |", "|---" * (len(ROWS) + 1) + "|"]
    for s in SCALES:
        lines.append(f"| {s:.2f} | " + " | ".join(f"{sums[(r, s)]:.2f}" for r, _ in ROWS) + " |")
    return lines + [""]


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "results", "denoise", "body_scale_probe.md")
    sets = [("Tuning part (four training subjects' held-out trials)", tune_trials()),
            ("Held-out subject 06 (disjoint test part)", sorted(glob.glob(os.path.join(DATA, "cmu", "06_*.bvh")))[:4])]
    if not all(t for _, t in sets):
        raise SystemExit("body_scale_probe: no CMU trials under " + DATA)
    lines = ["# Denoising a body of another size", "",
             "Command: `experiments/body_scale_probe.py`. Each trial's middle 90 frames as joints, scaled about the origin, "
             "N(0, 4 cm), seed 1; mean MPJPE (mm) of `nrmf denoise` with the shipped model. The training subjects' size is "
             "the model's motion library's median bones (host/tto/body_scale).", ""]
    with tempfile.TemporaryDirectory() as tmp:
        for name, trials in sets:
            sums, heights = probe(trials, tmp)
            lines += table(name, trials, sums, heights)
    write_result(out, "\n".join(lines))


if __name__ == "__main__":
    main()
