#!/usr/bin/python3
"""Training's kernel against the Eigen path and the FMA peak: BM_Field_ParamGrad
(values, then parameter gradients for per-sample seeds) for the tiled `cpu` evaluator and the Eigen
path it replaced, with values and input gradients beside them, all from one run of
build/bench_fields on this machine, with the machine's FMA peak measured in the same run.

Run (after scripts/setup.sh, on an idle machine):
  bench/param_grad.py --out results/bench/param_grad.md
"""
import argparse
import json
import os
import platform
import subprocess
import sys

from bench_report import write_report

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
FILTER = "Peak|ParamGrad|EvalGrad/(cpu|cpu-eigen)/8192|Eval/cpu/8192"


def cpu_model():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bench", default=os.path.join(ROOT, "build", "bench_fields"))
    p.add_argument("--nrmf", default=os.path.join(ROOT, "build", "nrmf"))
    p.add_argument("--out", required=True)
    args = p.parse_args()
    out = subprocess.run([args.bench, f"--benchmark_filter={FILTER}", "--benchmark_format=json", "--benchmark_min_time=1"],
                         check=True, capture_output=True, text=True).stdout
    runs = {b["name"].replace("/real_time", "").replace("/min_time:1.000", "").replace("/min_time:0.500", ""): b
            for b in json.loads(out)["benchmarks"]}
    peak_run = next(b for n, b in runs.items() if n.startswith("BM_Peak_FMA"))
    peak = peak_run["flops"]
    isa = next((line.split("field kernel:")[1].strip(" )") for line in
                subprocess.run([args.nrmf, "info"], capture_output=True, text=True).stdout.splitlines()
                if "field kernel:" in line), "unknown")
    lines = ["# Training's kernel: parameter gradients (issue 14 item 4)", "",
             f"Written by `bench/param_grad.py --out {args.out}`: one run of `build/bench_fields "
             f"--benchmark_filter='{FILTER}'` on this machine ({cpu_model()}, {os.cpu_count()} cores, field kernel "
             f"{isa}), the shipped pose field. Items are samples; GFLOP/s count 2 per multiply-add of the dense layers "
             "(values 1x, values + input gradients 2x, values + parameter gradients 3x the forward pass). The peak is "
             f"BM_Peak_FMA in the same run: {peak / 1e9:.1f} GFLOP/s ({int(peak_run['threads'])} threads, "
             f"{int(peak_run['lanes'])}-float FMAs).", "",
             "| benchmark | samples/s | GFLOP/s | share of the FMA peak |", "|---|---|---|---|"]
    for name, b in runs.items():
        if name.startswith("BM_Peak_FMA"):
            continue
        rate = b["items_per_second"]
        flops = rate * b["flops_per_item"]
        lines.append(f"| {name} | {rate:,.0f} | {flops / 1e9:.1f} | {100 * flops / peak:.0f} % |")
    tiled = runs.get("BM_Field_ParamGrad/cpu/2048")
    eigen = runs.get("BM_Field_ParamGrad/cpu-eigen/2048")
    if tiled and eigen:
        lines += ["", f"At training's batch (2048), the tiled parameter gradients run at "
                  f"{tiled['items_per_second'] / eigen['items_per_second']:.2f}x the Eigen path, "
                  f"{100 * tiled['items_per_second'] * tiled['flops_per_item'] / peak:.0f} % of the FMA peak."]
    lines.append("")
    write_report(args.out, "\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
