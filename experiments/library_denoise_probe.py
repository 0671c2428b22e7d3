#!/usr/bin/python3
"""Does motion matching carry denoising as it carries in-betweening? On 24 validation
clips (the middle 90 frames of trials at least 90 long, dealt as the task experiments deal them),
4 cm of noise: every 21-frame window of the Gaussian-smoothed joints (sigma 3, the best smoothing
of results/denoise) replaced by the kernel-weighted mean of its 64 nearest training windows (each
window in the canonical frame of its middle frame, whitened by 60 principal components of every
second frame), the windows every 2 frames averaged; with the whole training set and with only the
other datasets' trials. Writes results/denoise/library_windows.md.
Usage: experiments/library_denoise_probe.py [DATA_DIR]   (after the build; about a minute)
"""
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "build", "python"))
from validation_split import deal, joints_by_split  # noqa: E402

L, H = 21, 10          # window length, its middle frame
STEP, K, SPREAD = 2, 64, 0.4


def canonical(w):
    """The window in the frame of its middle frame (pelvis at the origin, hips along +x), with
    that frame's centre and turn."""
    c, h = w[H, 0], w[H, 1] - w[H, 2]
    a = np.arctan2(h[2], h[0])
    R = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    return (w - c) @ R.T, c, R


def features(z):
    return z[..., ::STEP, :, :].reshape(z.shape[0], -1)


def whitening(F):
    """Mean and the 60 leading principal directions of the features, each scaled to unit variance."""
    mu = F.mean(0)
    S = F[:: max(1, len(F) // 4096)] - mu
    e, V = np.linalg.eigh((S.T @ S / len(S)).astype(np.float64))
    e, V = e[::-1][:60], V[:, ::-1][:, :60]
    return mu, (V / np.sqrt(np.maximum(e, 1e-6))).astype(np.float32)


def gaussian(y, sigma):
    r = int(3 * sigma) + 1
    k = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma) ** 2)
    k /= k.sum()
    p = np.pad(y, ((r, r), (0, 0), (0, 0)), mode="edge")
    return np.stack([np.tensordot(k, p[t:t + 2 * r + 1], axes=(0, 0)) for t in range(len(y))])


def matched(q0, W, F, mu, B):
    """Each window of q0 (every 2 frames) replaced by the kernel mean of its K nearest library
    windows, the windows over a frame averaged."""
    Z = (F - mu) @ B
    acc, cnt = np.zeros_like(q0), np.zeros(len(q0))
    for s in range(0, len(q0) - L + 1, 2):
        zq, c, R = canonical(q0[s:s + L])
        d = (((features(zq[None]) - mu) @ B - Z) ** 2).sum(1)
        nn = np.argpartition(d, K)[:K]
        nn = nn[np.argsort(d[nn])]
        w = np.exp(-(d[nn] - d[nn[0]]) / (SPREAD * d[nn[0]] + 1e-12))
        w /= w.sum()
        acc[s:s + L] += np.tensordot(w, W[nn], axes=(0, 0)) @ R + c
        cnt[s:s + L] += 1
    return np.where(cnt[:, None, None] > 0, acc / np.maximum(cnt, 1)[:, None, None], q0)


def main():
    data = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "..", "shared", "data")
    train, val = joints_by_split(data)

    def middle(folder, y):
        if len(y) < 90:
            return None
        s = (len(y) - 90) // 2
        return os.path.basename(folder), y[s:s + 90]
    clips = deal(val, 24, middle)
    W, src = [], []
    for folder, y in train:
        for s in range(0, len(y) - L + 1, 3):
            W.append(canonical(y[s:s + L])[0])
            src.append(folder)
    W, src = np.array(W, dtype=np.float32), np.array(src)
    F = features(W)
    bases = {}
    rng = np.random.default_rng(0)
    err = {"gauss": [], "knn": [], "knn_else": []}
    for folder, y in clips:
        q0 = gaussian(y + rng.normal(0, 0.04, y.shape), 3.0)
        err["gauss"].append(np.linalg.norm(q0 - y, axis=-1).mean())
        for name, mask in (("knn", np.ones(len(W), bool)), ("knn_else", src != folder)):
            key = name if name == "knn" else folder
            if key not in bases:
                bases[key] = whitening(F[mask]) + (np.where(mask)[0],)
            mu, B, idx = bases[key]
            err[name].append(np.linalg.norm(matched(q0, W[idx], F[idx], mu, B) - y, axis=-1).mean())
    mean = {k: 1000 * np.mean(v) for k, v in err.items()}
    md = f"""# Motion matching as a denoiser (a probe)

Command: `experiments/library_denoise_probe.py`. {len(clips)} validation clips of 90 frames, 4 cm noise, {len(W)} training
windows of {L} frames (every 3 frames). MPJPE (mm):

| method | MPJPE (mm) |
|---|---|
| Gaussian smoothing, sigma 3 | {mean['gauss']:.2f} |
| each window the mean of its 64 nearest training windows | {mean['knn']:.2f} |
| the same with only the other datasets' trials | {mean['knn_else']:.2f} |

The nearest windows hold another person's body and another take's details: their mean is worse
than the smoothing it starts from, where the window prior's Gaussian (results/denoise, 17.33 mm
for its filter alone) keeps the observation and fills only what noise hides. In-betweening has no
observation over the gap, which is why the library carries it and not denoising.
"""
    with open(os.path.join(ROOT, "results", "denoise", "library_windows.md"), "w") as f:
        f.write(md)
    print(md)


if __name__ == "__main__":
    main()
