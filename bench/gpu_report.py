#!/usr/bin/python3
"""results/bench/gpu.md from the files bench/device_run.sh wrote (issue 42): the machine and the
Vulkan device named, every cell of `nrmf bench`, and the GPU floors checked. A Vulkan device whose
type is not a GPU (lavapipe) is said to be one; its rows are never GPU numbers.
Usage: bench/gpu_report.py RUN_DIR > results/bench/gpu.md"""
import json
import os
import re
import sys


def cell(cells, backend, op, batch):
    for c in cells:
        if c["backend"] == backend and c["op"] == op and c["batch"] == batch:
            return c
    return None


def table(doc):
    rows = ["| op | batch | backend | items/s | × cpu | wall µs/call | GPU µs/call | dispatch µs | parity |", "|---|---|---|---|---|---|---|---|---|"]
    for c in sorted(doc["cells"], key=lambda c: (["values", "gradients", "projection"].index(c["op"]), c["batch"], c["backend"])):
        if "skipped" in c:
            rows.append(f"| {c['op']} | {c['batch']} | {c['backend']} | not run: {c['skipped']} | | | | | |")
            continue
        dev = f"{c['device_s'] * 1e6:.1f}" if "device_s" in c else "-"
        disp = f"{c['dispatch_s'] * 1e6:.1f}" if "dispatch_s" in c else "-"
        rows.append(f"| {c['op']} | {c['batch']} | {c['backend']} | {c['items_per_s']:.4g} | {c['ratio_to_cpu']:.2f} | "
                    f"{c['wall_s'] * 1e6:.1f} | {dev} | {disp} | {c['parity']:.1e} {'ok' if c['parity_ok'] else 'FAILED'} |")
    return "\n".join(rows)


def main():
    run = sys.argv[1]
    log = open(os.path.join(run, "log.txt")).read() if os.path.exists(os.path.join(run, "log.txt")) else ""
    print("# Backends on the GPU machine (issue 42)\n")
    print(f"Written by `bench/gpu_report.py {run}` from the files of `bench/device_run.sh` on that machine.\n")
    for pat, label in [(r"model name\s*:\s*(.*)", "CPU"), (r"cores: (\d+)", "cores"), (r'PRETTY_NAME="(.*)"', "system")]:
        m = re.search(pat, log)
        if m:
            print(f"* {label}: {m.group(1)}")
    m = re.search(r"^GPU 0: (.*)$", log, re.M)
    print(f"* nvidia-smi: {m.group(1) if m else 'no GPU listed (see log.txt)'}")
    path = os.path.join(run, "bench.json")
    if not os.path.exists(path):
        print("\nNo `nrmf bench` output: every GPU row is **not measured**. What the machine had is in log.txt.")
        return
    doc = json.load(open(path))
    gpus = [d for d in doc["vulkan_devices"] if d["type"] in ("discrete", "integrated")]
    for d in doc["vulkan_devices"]:
        kind = "a GPU" if d in gpus else "**not a GPU**: its rows are CPU numbers"
        print(f"* Vulkan {d['backend']}: {d['name']} ({d['type']}, {d['driver']}, Vulkan {d['api']}), "
              f"{'staging copies' if d['staging'] else 'mapped memory'}, subgroup {d['subgroup_size']}: {kind}")
    if doc.get("vulkan_note"):
        print(f"* Vulkan: {doc['vulkan_note']}")
    print(f"* `{doc['command']}` on {doc['threads']} threads, CPU kernel {doc['cpu_kernel']}, {doc['seconds']:.0f} s; "
          f"parity {'holds everywhere' if doc['parity_ok'] else 'FAILED'}\n")
    print("## Floors\n")
    if not gpus:
        print("No GPU Vulkan device: the GPU floors are **not measured**.\n")
    for d in gpus:
        b = d["backend"]
        fg = cell(doc["cells"], b, "gradients", 65536)
        pr = cell(doc["cells"], b, "projection", 65536)
        checks = []
        if fg and "skipped" not in fg:
            checks.append(f"forward + input gradient at 65,536: {fg['ratio_to_cpu']:.1f}× the CPU path (floor 20×)")
            if "device_s" in fg:
                checks.append(f"GPU time {fg['device_s'] * 1e3:.2f} ms against wall {fg['wall_s'] * 1e3:.2f} ms: "
                              f"wall {fg['wall_s'] / fg['device_s']:.2f}× GPU (floor: within 2×)")
        else:
            checks.append("forward + input gradient at 65,536: not measured")
        if pr and "skipped" not in pr and pr["ratio_to_cpu"] > 0:
            checks.append(f"projection at 65,536: {pr['ratio_to_cpu']:.1f}× the CPU projection (floor 10×)")
        else:
            checks.append("projection at 65,536: not measured (or no CPU row beside it)")
        worst = max((c["parity"] for c in doc["cells"] if c["backend"] == b and "parity" in c), default=float("nan"))
        checks.append(f"worst parity {worst:.1e} (floor 1e-4)")
        for c in checks:
            print(f"* {b}: {c}")
    print("\n## Every cell\n")
    print(table(doc))
    tpath = os.path.join(run, "bench_trajectory.json")
    if os.path.exists(tpath):
        print("\n## The trajectory field\n")
        print(table(json.load(open(tpath))))


main()
