#!/usr/bin/python3
"""What a prior fitted straight to the training windows can say about an in-betweening gap
(in-betweening floors): on the same 24 validation clips as build/inbetween_experiment
(10 context frames, the gap, one target frame), the gap's joints as LERP of the joints plus a
residual predicted from the 11 known frames, in the canonical frame of the last context frame
(pelvis at the origin, hips turned to +x about +y):
  * linear: ridge regression of the residual on the known frames, fitted on every training window
    of 10 + G + 1 frames (stride 3): the Gaussian conditional mean of one window that spans the gap;
  * kNN: the mean residual of the K training windows whose known frames lie nearest (whitened
    PCA of the known frames, d components): motion matching, a prior that stores its data.
SLERP and NRMF's three fields are read from results/inbetween/metrics.csv. Near-duplicate takes (the Bandai
Namco sets hold the same action in several styles) put some validation clips close to training
windows; the per-folder means and the nearest-neighbour distance say how much of kNN's gain
that is. Writes results/inbetween/gap_priors.md.
Usage: experiments/gap_priors.py [DATA_DIR]   (after the build; about a minute)
"""
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "build", "python"))
from validation_split import deal, joints_by_split  # noqa: E402
from result_file import write_result  # noqa: E402

J, C = 22, 10


def validation_clips(val, frames, count=24):
    """The middle `frames` frames of the validation trials at least 65 long, dealt as the
    experiment deals them, with each clip's folder."""
    def middle(folder, y):
        if len(y) < 65:
            return None
        s0 = (len(y) - frames) // 2
        return os.path.basename(folder), y[s0:s0 + frames]
    return deal(val, count, middle)


def canonical(w):
    c = w[C - 1, 0]
    h = w[C - 1, 1] - w[C - 1, 2]
    a = np.arctan2(h[2], h[0])
    R = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    return (w - c) @ R.T


def known(z):
    return np.concatenate([z[:C].reshape(-1), z[-1].reshape(-1)])


def lerp(z, G):
    u = np.arange(1, G + 1) / (G + 1)
    return (1 - u)[:, None, None] * z[C - 1] + u[:, None, None] * z[-1]


def l2p(pred, truth):
    return float(np.linalg.norm((pred - truth).reshape(len(truth), -1), axis=1).mean())


def study(train, val, G):
    L = C + G + 1
    X, Y, source = [], [], []
    for folder, y in train:
        for s in range(0, len(y) - L + 1, 3):
            z = canonical(y[s:s + L])
            X.append(known(z))
            Y.append((z[C:L - 1] - lerp(z, G)).reshape(-1))
            source.append(folder)
    X, Y, source = np.array(X), np.array(Y), np.array(source)
    mx, my = X.mean(0), Y.mean(0)
    Xc = X - mx
    W = np.linalg.solve(Xc.T @ Xc + 1e-7 * len(X) * np.eye(X.shape[1]), Xc.T @ (Y - my))
    _, S, Vt = np.linalg.svd(Xc[::4], full_matrices=False)
    d = 60
    P = Vt[:d].T / (S[:d] / np.sqrt(len(Xc[::4])))
    F = Xc @ P
    rows = {"LERP of the joints": [], "linear (one window's Gaussian conditional mean)": []}
    for K in (8, 32):
        rows[f"kNN, K = {K}"] = []
    plain = "as `nrmf inbetween --library` finds it (60 whitened components, 64 nearest weighted exp(-(d - d0) / (0.4 d0)))"
    cross = "the same with a library of the other sources only (no clip of the query's dataset)"
    rows[plain], rows[cross] = [], []
    folders, nearest = [], []
    for folder, w in validation_clips(val, L):
        z = canonical(w)
        truth = z[C:L - 1]
        base = lerp(z, G)
        rows["LERP of the joints"].append(l2p(base, truth))
        rows["linear (one window's Gaussian conditional mean)"].append(l2p(base + (my + (known(z) - mx) @ W).reshape(G, J, 3), truth))
        dist = (((F - (known(z) - mx) @ P)) ** 2).sum(1)
        order = np.argsort(dist)
        for K in (8, 32):
            rows[f"kNN, K = {K}"].append(l2p(base + Y[order[:K]].mean(0).reshape(G, J, 3), truth))
        for idx, name in ((np.arange(len(dist)), plain), (np.flatnonzero(source != folder), cross)):
            near = idx[np.argsort(dist[idx])[:64]]
            weight = np.exp(-(dist[near] - dist[near[0]]) / (0.4 * dist[near[0]] + 1e-12))
            rows[name].append(l2p(base + ((weight / weight.sum()) @ Y[near]).reshape(G, J, 3), truth))
        folders.append(folder)
        nearest.append(float(np.sqrt(dist[order[0]] / d)))
    return len(X), rows, folders, nearest


def main():
    data = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "..", "shared", "data")
    train, val = joints_by_split(data)
    ref = {}
    # Method names hold commas and are not quoted: the gap first, the four numbers last.
    with open(os.path.join(ROOT, "results", "inbetween", "metrics.csv")) as f:
        for line in f.read().splitlines()[1:]:
            gap, rest = line.split(",", 1)
            method, l2p_value = rest.rsplit(",", 4)[:2]
            ref[(int(gap), method)] = float(l2p_value)
    md = ["# In-betweening: what a prior fitted to the training windows gives (validation split)", "",
          "Command: `experiments/gap_priors.py`. The 24 validation clips of build/inbetween_experiment (10 context "
          "frames, the gap, one target frame); the gap's joints as LERP of the joints plus a residual predicted from the 11 "
          "known frames in the canonical frame of the last context frame. Linear: ridge regression on every training window "
          "of 10 + G + 1 frames (stride 3), the Gaussian conditional mean of one window that spans the gap. kNN: the mean "
          "residual of the K training windows whose known frames lie nearest (whitened PCA, 60 components), a prior that "
          "stores its data (motion matching). SLERP and NRMF's three fields (without the motion library) from results/inbetween/metrics.csv.", "",
          "| gap | method | L2P | vs SLERP |", "|---|---|---|---|"]
    notes = []
    for G in (30, 45):
        n, rows, folders, nearest = study(train, val, G)
        slerp = ref[(G, "SLERP / LERP")]
        md.append(f"| {G} | SLERP (results/inbetween) | {slerp:.4f} | |")
        fields = ref[(G, "the three fields without the motion library")]
        md.append(f"| {G} | NRMF's three fields (results/inbetween) | {fields:.4f} | {100 * (fields / slerp - 1):+.1f} % |")
        for name, v in rows.items():
            md.append(f"| {G} | {name} | {np.mean(v):.4f} | {100 * (np.mean(v) / slerp - 1):+.1f} % |")
        per = []
        for folder in sorted(set(folders)):
            sel = [i for i, f in enumerate(folders) if f == folder]
            per.append(f"{folder} ({len(sel)} clips): LERP {np.mean([rows['LERP of the joints'][i] for i in sel]):.3f}, linear "
                       f"{np.mean([rows['linear (one window' + chr(39) + 's Gaussian conditional mean)'][i] for i in sel]):.3f}, kNN 8 "
                       f"{np.mean([rows['kNN, K = 8'][i] for i in sel]):.3f}")
        near = [i for i, x in enumerate(nearest) if x < 0.2]
        far = [i for i in range(len(nearest)) if i not in near]
        notes.append(f"* gap {G}, {n} training windows. Per folder: " + "; ".join(per) + ".")
        notes.append(f"* gap {G}, kNN 8 on the {len(near)} clips with a training window within 0.2 (whitened RMS) of their "
                     f"known frames: {np.mean([rows['kNN, K = 8'][i] for i in near]):.3f} against LERP "
                     f"{np.mean([rows['LERP of the joints'][i] for i in near]):.3f}; on the other {len(far)}: "
                     f"{np.mean([rows['kNN, K = 8'][i] for i in far]):.3f} against {np.mean([rows['LERP of the joints'][i] for i in far]):.3f}.")
    md += [""] + notes + [""]
    write_result(os.path.join(ROOT, "results", "inbetween", "gap_priors.md"), "\n".join(md))


if __name__ == "__main__":
    main()
