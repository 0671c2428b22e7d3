#!/usr/bin/python3
"""Denoise a clip from Python and plot it: the shipped CMU walk's joints with 4 cm of
noise, cleaned by nrmf.denoise, and the left wrist's height over time (truth, noisy, denoised).

Run (after scripts/setup.sh; Debian's python3-numpy and python3-matplotlib):
  PYTHONPATH=build/python examples/python/denoise_plot.py --out denoise.png
"""
import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import nrmf

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--motion", default=os.path.join(HERE, "..", "motion", "cmu_07_07.bvh"))
    p.add_argument("--sigma", type=float, default=0.04, help="noise, metres per coordinate")
    p.add_argument("--out", default="denoise.png")
    args = p.parse_args()

    walk = nrmf.read_bvh(args.motion)
    truth = walk.joints()
    noisy = truth + args.sigma * np.random.default_rng(0).standard_normal(truth.shape)
    result = nrmf.denoise(noisy)
    clean = result["joints"]

    def mpjpe(x):
        return 1000 * np.linalg.norm(x - truth, axis=-1).mean()

    print(f"{walk.frames} frames: noisy {mpjpe(noisy):.1f} mm, denoised {mpjpe(clean):.1f} mm "
          f"({result['metrics']['timings_s']['stage1'] + result['metrics']['timings_s']['stage2']:.2f} s of optimisation)")
    wrist = walk.names.index("left_wrist")
    t = np.arange(walk.frames) / walk.fps
    fig, ax = plt.subplots(figsize=(7, 3))
    ax.plot(t, noisy[:, wrist, 1], ".", color="#e15759", ms=3, label="noisy")
    ax.plot(t, truth[:, wrist, 1], color="#999999", lw=2, label="truth")
    ax.plot(t, clean[:, wrist, 1], color="#4e79a7", lw=1.5, label="nrmf.denoise")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("left wrist height (m)")
    ax.legend(loc="best", frameon=False)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print("wrote", args.out)


if __name__ == "__main__":
    main()
