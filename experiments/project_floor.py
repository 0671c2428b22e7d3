#!/usr/bin/python3
"""The `nrmf project` floor on denoised validation motion: the middle 90 frames of the
first three validation trials of each source folder, N(0, 4 cm) on every joint coordinate,
`nrmf denoise` with its defaults, then `nrmf project` with its defaults; per clip the mean pose f
before and after and the frames that converged. Writes results/project/summary.md.
Usage: experiments/project_floor.py [DATA_DIR]   (run from the repository root after the build)
"""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

NRMF = "build/nrmf"
DATA = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("NRMF_DATA", "../shared/data")


def run(*args):
    subprocess.run([NRMF, *args], capture_output=True, check=True)


def main():
    files = []
    for folder in sorted(d for d in os.listdir(DATA) if os.path.isdir(os.path.join(DATA, d))):
        names = sorted(f for f in os.listdir(os.path.join(DATA, folder)) if f.endswith(".bvh"))
        files += [os.path.join(DATA, folder, f) for k, f in enumerate(names) if k % 8 == 3][:3]  # the split rule
    rng = np.random.default_rng(0)
    rows, lowered, settled, conv, frames = [], 0, 0, 0, 0
    with tempfile.TemporaryDirectory() as tmp:
        for i, f in enumerate(files):
            p = lambda name: os.path.join(tmp, f"{name}{i}")
            run("convert", "--in", f, "--out", p("c") + ".bvh", "--joints", p("j") + ".npy")
            joints = np.load(p("j") + ".npy")
            start = max(0, (joints.shape[0] - 90) // 2)
            window = joints[start:start + 90]
            np.save(p("n") + ".npy", (window + rng.normal(0, 0.04, window.shape)).astype(np.float32))
            run("denoise", "--in", p("n") + ".npy", "--out", p("d") + ".npy", "--bvh", p("d") + ".bvh")
            run("project", "--in", p("d") + ".bvh", "--out", p("p") + ".bvh", "--metrics-out", p("m") + ".json")
            m = json.load(open(p("m") + ".json"))
            before, after = m["pose_f_mean_before"], m["pose_f_mean_after"]
            n, c = m["frames"], m["converged"]
            # A clip whose every frame is within project's tolerance before projecting has nothing
            # to lower: project takes no step (iterations_max 0) and returns it as it was.
            already = m["iterations_max"] == 0 and c == n
            lowered += after < before
            settled += already and not after < before
            conv += c
            frames += n
            rows.append(f"| {os.path.relpath(f, DATA)} | {n} | {before:.4f} | {after:.4f} | {c} ({100 * c / n:.0f} %) |")
    md = [
        "# `nrmf project` on denoised validation motion (issue 14 floor)",
        "",
        "Command: `experiments/project_floor.py`. The middle 90 frames of the first three validation trials of each source "
        "folder, N(0, 4 cm) on every joint coordinate, `nrmf denoise` then `nrmf project`, both with their defaults.",
        "",
        "| clip | frames | mean pose f, denoised | after project | converged frames |",
        "|---|---|---|---|---|",
        *rows,
        "",
        f"Mean pose f lowered on {lowered} of {len(rows)} clips; {settled} already on the set (every frame within project's "
        f"tolerance, so no step to take) (floor: every clip lowered or on the set: "
        f"{'met' if lowered + settled == len(rows) else 'missed'}); "
        f"{conv} of {frames} frames converged, {100 * conv / frames:.0f} % (floor 90 %: {'met' if conv >= 0.9 * frames else 'missed'}).",
        "",
    ]
    os.makedirs("results/project", exist_ok=True)
    with open("results/project/summary.md", "w") as out:
        out.write("\n".join(md))
    print("\n".join(md))


if __name__ == "__main__":
    main()
