#!/usr/bin/env python3
"""The floor on lavapipe: forward + input gradient at batch 8192, Vulkan over the fast CPU
path, both measured in the same run. The machine's speed drifts by 10-20 % over minutes, so it
runs the pair RUNS times (each run is one process measuring both) and reports every run's ratio
and their median, with the device named.

Usage: python3 bench/vulkan_ratio.py [RUNS] > results/bench/vulkan_ratio.md
"""
import json
import statistics
import subprocess
import sys

FILTER = "BM_Field_EvalGrad/(cpu|vulkan)/8192"


def one_run():
    out = subprocess.run(["build/bench_fields", f"--benchmark_filter={FILTER}", "--benchmark_format=json"],
                         check=True, capture_output=True, text=True).stdout
    data = json.loads(out)
    ips = {b["name"].split("/")[1]: b["items_per_second"] for b in data["benchmarks"] if "items_per_second" in b}
    return data["context"], ips["cpu"], ips["vulkan"]


def main():
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    results = [one_run() for _ in range(runs)]
    ctx = results[0][0]
    ratios = [v / c for _, c, v in results]
    print("# Vulkan (lavapipe) against the fast CPU path\n")
    print(f"Command: `python3 bench/vulkan_ratio.py {runs} > results/bench/vulkan_ratio.md` "
          f"(each run: `build/bench_fields --benchmark_filter='{FILTER}'`).\n")
    print(f"Machine: {ctx.get('num_cpus')} CPUs at {ctx.get('mhz_per_cpu')} MHz; Vulkan device: "
          f"{ctx.get('vulkan_device', 'n/a')}; first run {ctx.get('date')}.\n")
    print("| run | cpu samples/s | vulkan samples/s | vulkan / cpu |\n|---|---|---|---|")
    for i, (_, c, v) in enumerate(results):
        print(f"| {i + 1} | {c:,.0f} | {v:,.0f} | {v / c:.3f} |")
    med = statistics.median(ratios)
    print(f"\nMedian ratio {med:.3f} (issue 4 floor 0.08: {'met' if med >= 0.08 else 'missed'}; "
          f"range {min(ratios):.3f}-{max(ratios):.3f}).")


if __name__ == "__main__":
    main()
