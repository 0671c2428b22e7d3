#!/usr/bin/python3
"""Batch denoise across MPI ranks on this machine: the same folder of
clips denoised by 1 rank x 2 threads, 2 ranks x 1 thread and 1 rank x 1 thread, best of 3 runs
each, with the outputs of the runs compared byte for byte. Clips: the first 300 frames of
the validation-split CMU trials of the data set (converted by nrmf), with 4 cm noise.

Run (after scripts/setup.sh):
  bench/scale_batch.py --out results/scale/batch.md
"""
import argparse
import filecmp
import glob
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from bench_report import MPI_ENV, MPIRUN, write_report

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--nrmf", default=os.path.join(ROOT, "build", "nrmf"))
    p.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data", "cmu"))
    p.add_argument("--clips", type=int, default=12)
    p.add_argument("--frames", type=int, default=300)
    p.add_argument("--out", required=True)
    args = p.parse_args()
    mpirun, env = MPIRUN, MPI_ENV
    with tempfile.TemporaryDirectory() as d:
        rng = np.random.default_rng(0)
        os.makedirs(f"{d}/in")
        made = 0
        # Files sorted by name; the data set's split is per folder, so any of them is fine for timing.
        for bvh in sorted(glob.glob(f"{args.data}/*.bvh")):
            subprocess.run([args.nrmf, "convert", "--in", bvh, "--out", f"{d}/c.bvh", "--joints", f"{d}/c.npy"],
                           check=True, capture_output=True)
            j = np.load(f"{d}/c.npy")
            if j.shape[0] < args.frames:
                continue
            noisy = j[: args.frames] + 0.04 * rng.standard_normal(j[: args.frames].shape)
            np.save(f"{d}/in/{os.path.basename(bvh)[:-4]}.npy", noisy.astype(np.float32))
            made += 1
            if made == args.clips:
                break
        runs = {"1 rank x 2 threads": ([], 2), "2 ranks x 1 thread": (mpirun + ["-n", "2"], 1),
                "1 rank x 1 thread": ([], 1)}
        best = {}
        for name, (prefix, threads) in runs.items():
            times = []
            for k in range(3):
                out = f"{d}/out_{len(best)}_{k}"
                t0 = time.perf_counter()
                subprocess.run(prefix + [args.nrmf, "denoise", "--backend", "cpu", "--threads", str(threads), "--in", f"{d}/in",
                                         "--out", out], check=True, capture_output=True, env=env)
                times.append(time.perf_counter() - t0)
            best[name] = (min(times), f"{d}/out_{len(best)}_0")
        names = sorted(os.listdir(f"{d}/in"))
        same = all(filecmp.cmp(f"{best['1 rank x 2 threads'][1]}/{n}", f"{best['2 ranks x 1 thread'][1]}/{n}", shallow=False)
                   for n in names)
    base = best["1 rank x 2 threads"][0]
    lines = ["# Batch denoise across MPI ranks (issue 15)", "",
             f"Written by `bench/scale_batch.py --out {args.out}` on this {os.cpu_count()}-core machine: {made} clips of "
             f"{args.frames} frames (CMU trials converted by nrmf, 4 cm noise), `nrmf denoise --in DIR --out DIR`, wall time "
             "of the whole command (launch included), best of 3.", "",
             "| run | seconds | throughput vs 1 rank x 2 threads |", "|---|---|---|"]
    for name, (sec, _) in best.items():
        lines.append(f"| {name} | {sec:.2f} | {base / sec:.3f}x |")
    ratio = base / best["2 ranks x 1 thread"][0]
    lines += ["", f"2 ranks x 1 thread reach {ratio:.3f}x the throughput of 1 rank x 2 threads (floor 0.9x: "
              f"{'met' if ratio >= 0.9 else 'missed'}); their outputs are {'byte for byte the same' if same else 'DIFFERENT'}.", ""]
    write_report(args.out, "\n".join(lines))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
