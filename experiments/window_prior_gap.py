#!/usr/bin/python3
"""What the window prior alone can say about an in-betweening gap: on the middle
10 + G + 1 frames of 24 validation trials (at least 65 frames, dealt round-robin over the source
folders, as build/inbetween_experiment deals them), the gap's joints as the prior's Gaussian
conditional mean given the known frames (every window holding a gap frame, stride 2, frames
re-taken from the estimate three times), against LERP of the joints and the minimum of squared
second differences. L2P as the experiment's: the stacked 22 x 3 error's norm, mean over the gap.
Usage: experiments/window_prior_gap.py [GAP] [DATA_DIR]   (after the build; about 5 minutes)
"""
import os
import sys

import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "build", "python"))
import nrmf  # noqa: E402
from validation_split import bvh_folders, deal, is_validation  # noqa: E402

J, CONTEXT, STRIDE = 22, 10, 2


def load_prior(path):
    g = h5py.File(path, "r")["window_prior"]
    length = int(np.array(g["length"])[0])
    mean = np.array(g["mean"]).reshape(-1)
    basis = np.array(g["basis"]).T  # stored rank x dimension
    var = np.array(g["variance"])
    rest = float(np.array(g["residual_variance"])[0])
    precision = np.eye(mean.size) / rest + basis @ np.diag(1 / var - 1 / rest) @ basis.T
    return length, mean, precision


def validation_clips(data, frames, count=24):
    """The middle `frames` frames of the validation trials at least 65 long, as the experiment deals them."""
    def middle(folder, path):
        m, _ = nrmf.convert(path)
        if m.frames < 65:
            return None
        s0 = (m.frames - frames) // 2
        return m.joints()[s0:s0 + frames]
    val = {k: [p for i, p in enumerate(v) if is_validation(i)] for k, v in bvh_folders(data).items()}
    return deal(val, count, middle)


def window_map(x, known, length, mean, precision):
    """The Gaussian conditional mean of the unknown frames, each window's frame (centre, turn about
    +y putting the hips along +x) taken from the current estimate."""
    T = x.shape[0]
    starts = list(range(0, T - length + 1, STRIDE))
    if starts[-1] != T - length:
        starts.append(T - length)
    starts = [s for s in starts if not known[s:s + length].all()]
    n = length * J
    unknown = np.repeat(~known, J * 3)
    P4 = precision.reshape(n, 3, n, 3)
    for _ in range(3):
        H = np.zeros((T * J * 3,) * 2)
        b = np.zeros(T * J * 3)
        for s in starts:
            w = x[s:s + length]
            hips = (w[:, 1] - w[:, 2]).mean(0)
            a = np.arctan2(hips[2], hips[0])
            R = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
            # z = (C x R) p_window, C = I - 11^T / n the centring: A^T P A and A^T P mean by blocks.
            Q = np.einsum("ki,akbl,lj->aibj", R, P4, R, optimize=True)
            Q = Q - Q.mean(axis=0, keepdims=True)
            Q = Q - Q.mean(axis=2, keepdims=True)
            q = (precision @ mean).reshape(n, 3) @ R
            q = q - q.mean(axis=0, keepdims=True)
            idx = slice(s * J * 3, (s + length) * J * 3)
            H[idx, idx] += Q.reshape(n * 3, n * 3)
            b[idx] += q.reshape(-1)
        flat = x.reshape(-1).copy()
        rhs = b[unknown] - H[np.ix_(unknown, ~unknown)] @ flat[~unknown]
        flat[unknown] = np.linalg.solve(H[np.ix_(unknown, unknown)], rhs)
        x = flat.reshape(T, J, 3)
    return x


def main():
    gap = int(sys.argv[1]) if len(sys.argv) > 1 else 30
    data = sys.argv[2] if len(sys.argv) > 2 else os.path.join(ROOT, "..", "shared", "data")
    length, mean, precision = load_prior(os.path.join(ROOT, "models", "nrmf.h5"))
    T = CONTEXT + gap + 1
    known = np.ones(T, bool)
    known[CONTEXT:CONTEXT + gap] = False
    d2 = np.zeros((T - 2, T))
    for t in range(T - 2):
        d2[t, t:t + 3] = [1, -2, 1]
    hs = d2.T @ d2
    scores = {"LERP of the joints": [], "minimum second differences": [], "window prior's conditional mean": []}
    clips = validation_clips(data, T)
    for gt in clips:
        lerp = gt.copy()
        for t in range(CONTEXT, CONTEXT + gap):
            u = (t - CONTEXT + 1) / (gap + 1)
            lerp[t] = (1 - u) * gt[CONTEXT - 1] + u * gt[CONTEXT + gap]
        smooth = gt.reshape(T, -1).copy()
        smooth[~known] = np.linalg.solve(hs[np.ix_(~known, ~known)], -hs[np.ix_(~known, known)] @ smooth[known])
        fills = [lerp, smooth.reshape(T, J, 3), window_map(lerp, known, length, mean, precision)]
        for name, fill in zip(scores, fills):
            err = (fill - gt)[CONTEXT:CONTEXT + gap].reshape(gap, -1)
            scores[name].append(np.linalg.norm(err, axis=1).mean())
    print(f"gap {gap}, {len(clips)} windows, L2P (m):")
    for name, v in scores.items():
        print(f"  {name}: {np.mean(v):.4f}")


if __name__ == "__main__":
    main()
