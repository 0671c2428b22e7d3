#!/usr/bin/python3
"""The CPU field path against the machine's limit and PyTorch, in one run (issue 43): forward +
input gradient of the shipped pose field (BM_Field_EvalGrad/cpu) with the AVX-512 and the AVX2
kernels (NRMF_CPU_KERNEL), each against its own FMA peak (BM_Peak_FMA), and bench/torch_fields.py
on the same network, same machine, right after.

Usage: /usr/bin/python3 bench/cpu_latency.py --out results/bench/cpu_latency.md   (about 2 minutes)
"""
import argparse
import json
import os
import subprocess
import sys

from bench_report import write_report

BATCHES = [1, 16, 64, 512, 1024, 8192]


def bench(isa):
    filt = "BM_Peak_FMA|BM_Field_EvalGrad/cpu/(" + "|".join(map(str, BATCHES)) + ")$"
    env = dict(os.environ, NRMF_CPU_KERNEL=isa)
    out = subprocess.run(["build/bench_fields", f"--benchmark_filter={filt}", "--benchmark_format=json", "--benchmark_min_time=0.5"],
                         env=env, check=True, capture_output=True, text=True).stdout
    data = json.loads(out)
    peak = next(b for b in data["benchmarks"] if b["name"].startswith("BM_Peak_FMA"))["flops"]
    rows = {}
    for b in data["benchmarks"]:
        if b["name"].startswith("BM_Field_EvalGrad/cpu/"):
            batch = int(b["name"].split("/")[2])
            rows[batch] = {"items": b["items_per_second"], "us_per_call": b["real_time"] / 1e3 if b["time_unit"] == "ns" else b["real_time"],
                           "share": b["items_per_second"] * b["flops_per_item"] / peak}
    return peak, rows, data["context"]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", required=True)
    a = p.parse_args()
    os.chdir(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    results = {isa: bench(isa) for isa in ("avx512", "avx2")}
    torch_json = "/tmp/nrmf_torch_latency.json"
    subprocess.run([sys.executable, "bench/torch_fields.py", "--batches", ",".join(map(str, BATCHES)), "--out", torch_json],
                   check=True, capture_output=True, text=True)
    t = json.load(open(torch_json))
    torch_rows = {r["batch"]: r for r in t["timings"]}
    ctx = results["avx512"][2]
    lines = ["# The CPU field path: latency, share of peak, PyTorch (issue 43)", "",
             f"Command: `/usr/bin/python3 bench/cpu_latency.py --out {a.out}` (one run: both kernels, then PyTorch).", "",
             f"Machine: {ctx.get('num_cpus')} CPUs at {ctx.get('mhz_per_cpu')} MHz; FMA peak {results['avx512'][0] / 1e9:.0f} GFLOP/s "
             f"(AVX-512), {results['avx2'][0] / 1e9:.0f} GFLOP/s (AVX2), BM_Peak_FMA in the same run.",
             f"PyTorch {t['torch']}, OpenBLAS {t['openblas']['core']} ({t['openblas']['library']}), agreement with nrmf "
             f"{'within 1e-4' if t['agrees'] else 'FAILED'}; its best of {t['threads_tried']} threads per batch.", "",
             "Forward + input gradient of the shipped pose field, items (samples) per second:", "",
             "| batch | AVX-512 items/s | µs/call | % of peak | AVX2 items/s | µs/call | % of peak | PyTorch items/s | AVX-512 / PyTorch | AVX2 / PyTorch |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for b in BATCHES:
        x, y, pt = results["avx512"][1][b], results["avx2"][1][b], torch_rows[b]["items_per_second"]
        lines.append(f"| {b} | {x['items']:,.0f} | {x['us_per_call']:.1f} | {100 * x['share']:.0f} % | {y['items']:,.0f} | {y['us_per_call']:.1f} | "
                     f"{100 * y['share']:.0f} % | {pt:,.0f} | {x['items'] / pt:.1f}× | {y['items'] / pt:.1f}× |")
    write_report(a.out, "\n".join(lines) + "\n")


main()
