#!/usr/bin/python3
"""End-to-end task timings and memory: runs the real `nrmf` on clips of 60, 300 and
3000 frames cut from one long data trial (played forward then backward to reach 3000 frames
without a jump) and reports the median wall time of several runs, the per-stage timings the
task writes to --metrics-out, peak resident memory (getrusage of the child) and accuracy.

Run: bench/perf_tasks.py --out results/perf/tasks.json   (needs numpy; --runs 5 by default)
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np


def run(cmd, metrics):
    """Wall seconds and peak RSS (MiB) of one child; raises on failure."""
    with tempfile.TemporaryFile() as err:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        p.returncode = os.waitstatus_to_exitcode(status)
        err.seek(0)
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed: {err.read().decode()}")
    with open(metrics) as f:
        m = json.load(f)
    return wall, ru.ru_maxrss / 1024.0, m


def tiled_frames(n, frames):
    """Indices of `frames` frames of an n-frame clip played forward, then backward, then forward...,
    so long clips have no jump."""
    period = 2 * n - 2
    idx = np.arange(frames) % period
    return np.where(idx < n, idx, period - idx)


def write_bvh(template, frames_idx, path):
    """A canonical BVH whose motion lines are the template's lines at frames_idx."""
    with open(template) as f:
        lines = f.read().splitlines()
    m = lines.index("MOTION")
    body = lines[m + 3:]
    out = lines[:m + 1] + [f"Frames: {len(frames_idx)}", lines[m + 2]] + [body[i] for i in frames_idx]
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def mpjpe_mm(a, b):
    return float(np.linalg.norm(a - b, axis=-1).mean() * 1000)


def acc_err(a, b, fps=30.0):
    acc = lambda x: (x[2:] - 2 * x[1:-1] + x[:-2]) * fps * fps
    return float(np.linalg.norm(acc(a) - acc(b), axis=-1).mean())


def project(joints, cam):
    R, t = np.array(cam["R"]), np.array(cam["t"])
    xc = joints @ R.T + t
    u = cam["fx"] * xc[..., 0] / xc[..., 2] + cam["cx"]
    v = cam["fy"] * xc[..., 1] / xc[..., 2] + cam["cy"]
    return np.stack([u, v], axis=-1)


def median_of(cmd, runs, metrics):
    walls, rss, m = [], [], None
    for _ in range(runs):
        if os.path.exists(metrics):
            os.remove(metrics)
        wall, mem, m = run(cmd, metrics)
        walls.append(wall)
        rss.append(mem)
    return {"wall_s_median": float(np.median(walls)), "wall_s_all": walls, "peak_rss_mib": max(rss),
            "task_timings_s": m.get("timings_s", {}), "command": " ".join(cmd)}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--nrmf", default="build/nrmf")
    p.add_argument("--trial", default="../shared/data/cmu/01_06.bvh", help="a long data trial (CMU 01_06: 1284 frames at 30 fps)")
    p.add_argument("--frames", default="60,300,3000")
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--backend", default="auto", help="what a user gets by default; cpu skips the Vulkan probe")
    p.add_argument("--train-steps", type=int, default=0,
                   help="also time `nrmf train --samples 300000` (the shipped model's sample count) with this many steps per field, once")
    p.add_argument("--out", required=True)
    args = p.parse_args()
    rng = np.random.default_rng(0)
    common = ["--backend", args.backend]
    results = {"command": " ".join(sys.argv), "trial": args.trial, "runs": args.runs, "backend": args.backend,
               "cpus": os.cpu_count(), "tasks": []}
    cam = {"fx": 1000.0, "fy": 1000.0, "cx": 500.0, "cy": 500.0, "width": 1000, "height": 1000,
           "R": [[1, 0, 0], [0, -1, 0], [0, 0, -1]], "t": [0.0, 1.0, 6.0]}
    with tempfile.TemporaryDirectory() as d:
        subprocess.run([args.nrmf, "convert", "--in", args.trial, "--out", f"{d}/trial.bvh", "--joints", f"{d}/trial.npy"],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        full = np.load(f"{d}/trial.npy")
        with open(f"{d}/cam.json", "w") as f:
            json.dump(cam, f)
        for T in (int(x) for x in args.frames.split(",")):
            idx = tiled_frames(len(full), T)
            clean = full[idx]
            write_bvh(f"{d}/trial.bvh", list(idx), f"{d}/clip{T}.bvh")
            noisy = clean + rng.normal(0, 0.04, clean.shape)
            np.save(f"{d}/noisy{T}.npy", noisy.astype(np.float32))
            r = median_of([args.nrmf, "denoise", "--in", f"{d}/noisy{T}.npy", "--out", f"{d}/den{T}.npy",
                           "--metrics-out", f"{d}/m.json"] + common, args.runs, f"{d}/m.json")
            out = np.load(f"{d}/den{T}.npy")
            r.update(task="denoise", frames=T, mpjpe_mm=mpjpe_mm(out, clean), input_mpjpe_mm=mpjpe_mm(noisy, clean),
                     acc_err=acc_err(out, clean))
            results["tasks"].append(r)

            gap = min(45, T - 15)
            g0 = (T - gap) // 2
            r = median_of([args.nrmf, "inbetween", "--in", f"{d}/clip{T}.bvh", "--gap", f"{g0}:{g0 + gap}", "--out", f"{d}/ib{T}.bvh",
                           "--joints", f"{d}/ib{T}.npy", "--metrics-out", f"{d}/m.json"] + common, args.runs, f"{d}/m.json")
            out = np.load(f"{d}/ib{T}.npy")
            r.update(task="inbetween", frames=T, gap=gap, gap_mpjpe_mm=mpjpe_mm(out[g0:g0 + gap], clean[g0:g0 + gap]))
            results["tasks"].append(r)

            uv = project(clean, cam) + rng.normal(0, 2.0, clean.shape[:2] + (2,))
            kp = np.concatenate([uv, np.ones(clean.shape[:2] + (1,))], axis=-1)
            init = clean + rng.normal(0, 0.05, clean.shape) + rng.normal(0, 0.1, (T, 1, 1)) * np.array([0, 0, 1.0])
            np.save(f"{d}/kp{T}.npy", kp.astype(np.float32))
            np.save(f"{d}/init{T}.npy", init.astype(np.float32))
            r = median_of([args.nrmf, "fit2d", "--keypoints", f"{d}/kp{T}.npy", "--camera", f"{d}/cam.json", "--init", f"{d}/init{T}.npy",
                           "--out", f"{d}/fit{T}.npy", "--metrics-out", f"{d}/m.json"] + common, args.runs, f"{d}/m.json")
            out = np.load(f"{d}/fit{T}.npy")
            r.update(task="fit2d", frames=T, mpjpe_mm=mpjpe_mm(out, clean), init_mpjpe_mm=mpjpe_mm(init, clean),
                     acc_err=acc_err(out, clean), init_acc_err=acc_err(init, clean))
            results["tasks"].append(r)
            for t in results["tasks"][-3:]:
                print(f"{t['task']:9s} {T:5d} frames: {t['wall_s_median']:.3f} s, {t['peak_rss_mib']:.0f} MiB", flush=True)
        if args.train_steps > 0:
            cmd = [args.nrmf, "train", "--out", f"{d}/model.h5", "--samples", "300000", "--steps", str(args.train_steps),
                   "--batch", "2048", "--seed", "0", "--metrics-out", f"{d}/m.json"]
            wall, mem, m = run(cmd, f"{d}/m.json")
            results["train"] = {"command": " ".join(cmd), "wall_s": wall, "peak_rss_mib": mem, "metrics": m}
            print(f"train: {wall:.1f} s, {mem:.0f} MiB", flush=True)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(results, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
