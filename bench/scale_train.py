#!/usr/bin/python3
"""Training across MPI ranks on this machine and a cost model for N machines:
`nrmf train` on the data set's CMU folder by 1 rank x 2 threads, 2 ranks x 1 thread and 1 rank x
1 thread (its own target cache each, so the target search is timed too), the weights of the first
two compared bit for bit, then the bytes one step moves and what N machines on a stated network
would gain. The batch-denoise half is results/scale/batch.md (bench/scale_batch.py).

Run (after scripts/setup.sh):
  bench/scale_train.py --out results/scale/summary.md
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np

from bench_report import MPI_ENV, MPIRUN, write_report

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
LEAF_ROWS = 256  # host/training/trainer.cpp: rows per gradient leaf
# (name, bandwidth in bytes/s, one-message latency in s): stated, not measured.
NETWORKS = [("10 GbE", 1.25e9, 20e-6), ("100 Gb/s InfiniBand", 12.5e9, 2e-6)]


def params_of(model):
    """Trained parameters per field: the weights and biases (not the input normalisation)."""
    with h5py.File(model, "r") as f:
        return {field: sum(g[d].size for g in f["fields"][field].values() if isinstance(g, h5py.Group) for d in g)
                for field in f["fields"]}


def weights(model):
    with h5py.File(model, "r") as f:
        arrays = []
        f["fields"].visititems(lambda k, v: arrays.append((k, v[()])) if isinstance(v, h5py.Dataset) else None)
        return dict(arrays)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--nrmf", default=os.path.join(ROOT, "build", "nrmf"))
    p.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data", "cmu"))
    p.add_argument("--samples", type=int, default=20000)
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--steps", type=int, default=60)
    p.add_argument("--batch", type=int, default=2048)
    p.add_argument("--out", required=True)
    args = p.parse_args()
    mpirun, env = MPIRUN + ["-n", "2"], MPI_ENV
    runs = {"1 rank x 2 threads": ([], 2), "2 ranks x 1 thread": (mpirun, 1), "1 rank x 1 thread": ([], 1)}
    res = {}
    with tempfile.TemporaryDirectory() as d:
        for i, (name, (prefix, threads)) in enumerate(runs.items()):
            best = None
            for rep in range(args.repeats):
                model, metrics = f"{d}/m{i}_{rep}.h5", f"{d}/m{i}_{rep}.json"
                subprocess.run(prefix + [args.nrmf, "train", "--data", args.data, "--out", model, "--samples", str(args.samples),
                                         "--steps", str(args.steps), "--batch", str(args.batch), "--threads", str(threads),
                                         "--metrics-out", metrics], check=True, capture_output=True, env=env)
                m = json.load(open(metrics))
                fields = m["fields"]
                r = {"steps_per_s": 3 * args.steps / sum(f["train_seconds"] for f in fields.values()),
                     "queries_per_s": 3 * args.samples / sum(f["target_seconds"] for f in fields.values()),
                     "step_s": {k: f["train_seconds"] / args.steps for k, f in fields.items()},
                     "states": m["provenance"]["train_states"], "model": model}
                if best is None:
                    best = r
                else:  # the best of the repeats, each measure on its own: the machine's speed drifts
                    best["steps_per_s"] = max(best["steps_per_s"], r["steps_per_s"])
                    best["queries_per_s"] = max(best["queries_per_s"], r["queries_per_s"])
                    best["step_s"] = {k: min(best["step_s"][k], r["step_s"][k]) for k in r["step_s"]}
            res[name] = best
        a, b = weights(res["1 rank x 2 threads"]["model"]), weights(res["2 ranks x 1 thread"]["model"])
        same = a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
        params = params_of(res["1 rank x 2 threads"]["model"])
    base = res["1 rank x 2 threads"]
    two = res["2 ranks x 1 thread"]
    step_ratio = two["steps_per_s"] / base["steps_per_s"]
    query_ratio = two["queries_per_s"] / base["queries_per_s"]
    lines = ["# Scaling nrmf over MPI ranks (issue 15)", "",
             f"Written by `bench/scale_train.py --out {args.out}` on this {os.cpu_count()}-core machine. Training: "
             f"`nrmf train --data {os.path.relpath(args.data, ROOT)} --samples {args.samples} --steps {args.steps} --batch {args.batch}` "
             f"({base['states']} training states), each run with its own target cache, best of {args.repeats} runs; steps/s "
             "over the three fields' training time, target queries/s over their target searches (index build included). The batch-denoise half "
             "is [batch.md](batch.md) (`bench/scale_batch.py`).", "",
             "## Measured on this machine", "",
             "| run | training steps/s | target queries/s | vs 1 rank x 2 threads (steps, queries) |", "|---|---|---|---|"]
    for name, r in res.items():
        lines.append(f"| {name} | {r['steps_per_s']:.2f} | {r['queries_per_s']:.0f} | "
                     f"{r['steps_per_s'] / base['steps_per_s']:.3f}x, {r['queries_per_s'] / base['queries_per_s']:.3f}x |")
    lines += ["", f"2 ranks x 1 thread reach {step_ratio:.3f}x the training-step throughput of 1 rank x 2 threads "
              f"(floor 0.85x: {'met' if step_ratio >= 0.85 else 'missed'}) and {query_ratio:.3f}x its target queries; "
              f"the two models' weights are {'bit for bit the same' if same else 'DIFFERENT'}.", "",
              "## Bytes per step and a cost model for N machines", "",
              "Each step sums a gradient of P floats over the ranks with a fixed tree: a reduce-scatter (MPI_Alltoallv of "
              "segments) and an allgather, so each rank sends and receives 2 (N - 1) / N x 4P bytes, in 2 (N - 1) messages. "
              "The model: t(N) = t1 / N + 2 (N - 1) / N x 4P / bandwidth + 2 (N - 1) x latency, with t1 the measured step "
              f"time of 1 rank x 1 thread (batch {args.batch}); efficiency = (t1 / N) / t(N). A step has "
              f"{(args.batch + LEAF_ROWS - 1) // LEAF_ROWS} leaves of {LEAF_ROWS} rows, so at most that many ranks share one "
              "(a larger --batch goes further). Networks are stated, not measured.", "",
              "| field | P | bytes per allreduce (4P) | t1 (ms) |", "|---|---|---|---|"]
    t1 = res["1 rank x 1 thread"]["step_s"]
    for k in ["pose", "velocity", "acceleration"]:
        lines.append(f"| {k} | {params[k]} | {4 * params[k] / 1e6:.2f} MB | {1e3 * t1[k]:.1f} |")
    P = max(params.values())
    t = max(t1.values())
    lines += ["", f"For the largest field (P = {P}, t1 = {1e3 * t:.1f} ms):", "",
              "| network | N = 2 | N = 4 | N = 8 | where efficiency falls below 50 % |", "|---|---|---|---|---|"]
    max_ranks = (args.batch + LEAF_ROWS - 1) // LEAF_ROWS
    for net, bw, lat in NETWORKS:
        def step(n):  # the model's t(N)
            return t / n + 2 * (n - 1) / n * 4 * P / bw + 2 * (n - 1) * lat

        def eff(n):
            return (t / n) / step(n)
        cells = [f"{100 * eff(n):.0f} % ({t / step(n):.2f}x)" for n in (2, 4, 8)]
        stop = next((n for n in range(2, 1025) if eff(n) < 0.5), None)
        where = f"N = {stop}" if stop is not None else "beyond N = 1024"
        if stop is None or stop > max_ranks:
            where += f" (but only {max_ranks} ranks have leaves at batch {args.batch})"
        lines.append(f"| {net} | " + " | ".join(cells) + f" | {where} |")
    lines += ["", "Scaling stops where the allreduce time reaches the shrinking compute share: the bytes per step do not "
              "fall with N while the compute does. The target search needs no exchange with a replicated index (each rank "
              "takes a share of the queries, one allgather of the targets at the end); with --shard-index each query's k "
              "candidates (12 bytes each) travel from every shard to the query's owner.", ""]
    write_report(args.out, "\n".join(lines))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
