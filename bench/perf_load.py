#!/usr/bin/python3
"""Speed under load: the demo and a 300-frame denoise with default threads, on an
idle machine, beside one and two CPU-bound processes, and as two nrmf processes started together.
Writes a markdown table with the slowdown of each against its idle time and the issue's floors.

Run: bench/perf_load.py --out results/perf/load.md   (needs numpy; --runs 3 by default)
     --env VAR=VALUE ... runs nrmf with extra environment (to compare OpenMP wait policies)
"""
import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

from bench_report import write_report


def hog():
    """A CPU-bound process (one core, no memory traffic) until killed."""
    return subprocess.Popen([sys.executable, "-c", "while True: pass"])


def timed(cmds, env):
    """Start every command at once; wall seconds and CPU seconds (user + sys) of each."""
    t0 = time.perf_counter()
    procs = [subprocess.Popen(c, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env) for c in cmds]
    out = []
    for p in procs:
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        err = p.stderr.read().decode()
        p.stderr.close()
        if os.waitstatus_to_exitcode(status) != 0:
            raise RuntimeError(f"{' '.join(p.args)} failed: {err}")
        out.append((wall, ru.ru_utime + ru.ru_stime))
    return out


def scenario(cmds, env, hogs, runs):
    """Median wall and CPU seconds of `cmds` (started together) beside `hogs` CPU-bound processes."""
    walls, cpus = [], []
    for _ in range(runs):
        hs = [hog() for _ in range(hogs)]
        try:
            time.sleep(0.3 if hogs else 0.0)
            for wall, cpu in timed(cmds, env):
                walls.append(wall)
                cpus.append(cpu)
        finally:
            for h in hs:
                h.kill()
                h.wait()
    return float(np.median(walls)), float(np.median(cpus))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--nrmf", default="build/nrmf")
    p.add_argument("--trial", default="../shared/data/cmu/01_06.bvh")
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--env", nargs="*", default=[], help="VAR=VALUE pairs added to nrmf's environment")
    p.add_argument("--out", required=True)
    args = p.parse_args()
    env = dict(os.environ)
    for kv in args.env:
        k, v = kv.split("=", 1)
        env[k] = v
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as d:
        subprocess.run([args.nrmf, "convert", "--in", args.trial, "--out", f"{d}/t.bvh", "--joints", f"{d}/t.npy"],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        clean = np.load(f"{d}/t.npy")[:300]
        np.save(f"{d}/noisy.npy", (clean + rng.normal(0, 0.04, clean.shape)).astype(np.float32))
        tasks = {
            "denoise 300 frames": [args.nrmf, "denoise", "--in", f"{d}/noisy.npy", "--out", f"{d}/den.npy", "--backend", "cpu"],
            "demo": [args.nrmf, "demo", "--out", f"{d}/demo", "--backend", "cpu"],
        }
        # Fixed threads through OMP_NUM_THREADS turn nrmf's adaptation off: what every run was before.
        fixed = dict(env, OMP_NUM_THREADS=str(os.cpu_count()))
        rows = []
        for name, cmd in tasks.items():
            if name == "demo":
                # Two demos at once must not write one folder.
                pair = [cmd, [args.nrmf, "demo", "--out", f"{d}/demo2", "--backend", "cpu"]]
            else:
                pair = [cmd, cmd[:5] + [f"{d}/den_b.npy"] + cmd[6:]]
            for label, e in (("adaptive (default)", env), (f"fixed {os.cpu_count()} threads (before)", fixed)):
                res = {"idle": scenario([cmd], e, 0, args.runs),
                       "beside 1 CPU-bound process": scenario([cmd], e, 1, args.runs),
                       "beside 2 CPU-bound processes": scenario([cmd], e, 2, args.runs),
                       "two nrmf at once": scenario(pair, e, 0, args.runs)}
                rows.append((name, label, res))
                print(name, label, {k: round(v[0], 3) for k, v in res.items()}, flush=True)

    floors = {("denoise 300 frames", "beside 1 CPU-bound process"): 1.7,
              ("denoise 300 frames", "beside 2 CPU-bound processes"): 3.5}
    lines = ["# Speed under load (issue 19, item 1)", "",
             f"Command: `bench/perf_load.py --out {args.out} --runs {args.runs}"
             + (" --env " + " ".join(args.env) if args.env else "") + "`.", "",
             f"Machine: {os.cpu_count()} cores ({platform.processor() or platform.machine()}), `--backend cpu`, "
             f"median of {args.runs} runs; a CPU-bound process is a Python busy loop started 0.3 s before nrmf. "
             "*Adaptive* is nrmf's default (threads follow the CPU time other processes take, "
             "docs/performance.md); *fixed* sets `OMP_NUM_THREADS`, which turns the adaptation off and is what "
             "every run did before. Slowdown is wall time over the same mode's idle wall time; by the issue's "
             "reckoning a fair share of 2 cores would give 1.3x beside one CPU-bound process and 3x beside two.", "",
             "| task | threads | situation | wall s | CPU s | slowdown | floor |", "|---|---|---|---|---|---|---|"]
    idle_of = {}
    for name, label, res in rows:
        idle = res["idle"][0]
        idle_of[(name, label)] = idle
        for sit, (wall, cpu) in res.items():
            f = floors.get((name, sit)) if label.startswith("adaptive") else None
            verdict = "" if f is None else f"≤ {f}x: {'met' if wall / idle <= f else '**missed**'}"
            lines.append(f"| {name} | {label} | {sit} | {wall:.3f} | {cpu:.2f} | {wall / idle:.2f}x | {verdict} |")
    lines.append("")
    for name in tasks:
        a, b = [v for (n, _), v in idle_of.items() if n == name]
        lines.append(f"* {name}, idle: adaptive {a:.3f} s, fixed {b:.3f} s ({(a / b - 1) * 100:+.1f} %; the issue's floor: no worse).")
    lines.append("")
    write_report(args.out, "\n".join(lines), echo=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
