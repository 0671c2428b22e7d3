#!/usr/bin/python3
"""NRMF's pose field as a prior inside a PyTorch fitting loop: the shipped walk's local
rotations with noise (0.15 rad per joint), fitted by Adam on quaternions to the noisy ones plus
the pose field's distance (nrmf.torch.FieldPrior, whose backward is nrmf's C++ gradient).

Run (after scripts/setup.sh; Debian's python3-torch):
  PYTHONPATH=build/python examples/python/prior_fit.py
"""
import argparse
import json
import os

import numpy as np
import torch

import nrmf
import nrmf.torch

HERE = os.path.dirname(os.path.abspath(__file__))


def rotate(theta, xi):
    """theta * Exp(xi) for quaternions (..., 4) and so(3) vectors (..., 3)."""
    a = np.linalg.norm(xi, axis=-1, keepdims=True)
    e = np.concatenate([np.cos(a / 2), np.sinc(a / (2 * np.pi)) / 2 * xi], axis=-1)
    w1, x1, y1, z1 = np.moveaxis(theta, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(e, -1, 0)
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=-1)


def angle(a, b):
    """Mean geodesic angle (degrees) between quaternion sets."""
    return float(np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(a * b, axis=-1)), 0, 1))).mean())


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--motion", default=os.path.join(HERE, "..", "motion", "cmu_07_07.bvh"))
    p.add_argument("--noise", type=float, default=0.15, help="rad per joint")
    p.add_argument("--weight", type=float, default=2.0, help="weight of the pose field's distance")
    p.add_argument("--steps", type=int, default=150)
    p.add_argument("--json", help="also write the numbers here")
    args = p.parse_args()

    theta, _, _ = nrmf.states(nrmf.read_bvh(args.motion))
    rng = np.random.default_rng(0)
    noisy = rotate(theta, args.noise * rng.standard_normal((*theta.shape[:-1], 3)))
    prior = nrmf.torch.FieldPrior("pose")
    target = torch.tensor(noisy, dtype=torch.float32)
    q = target.clone().requires_grad_(True)
    opt = torch.optim.Adam([q], lr=0.005)
    for step in range(args.steps):
        opt.zero_grad()
        unit = q / q.norm(dim=-1, keepdim=True)
        # Quaternions q and -q are one rotation: the data term compares in the target's hemisphere.
        data = ((unit - target) ** 2).sum(dim=(-1, -2))
        f = prior(unit)
        loss = (data + args.weight * f).sum()
        loss.backward()
        opt.step()
    fitted = (q / q.norm(dim=-1, keepdim=True)).detach().double().numpy()
    model = prior.model
    out = {
        "pose_field_noisy": float(model.pose(noisy).mean()),
        "pose_field_fitted": float(model.pose(fitted).mean()),
        "pose_field_truth": float(model.pose(theta).mean()),
        "angle_error_noisy_deg": angle(noisy, theta),
        "angle_error_fitted_deg": angle(fitted, theta),
    }
    print(f"pose field (mean over {theta.shape[0]} frames): noisy {out['pose_field_noisy']:.4f}, fitted "
          f"{out['pose_field_fitted']:.4f}, truth {out['pose_field_truth']:.4f}")
    print(f"angle to the truth per joint: noisy {out['angle_error_noisy_deg']:.2f} deg, fitted {out['angle_error_fitted_deg']:.2f} deg")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
