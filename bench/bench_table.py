#!/usr/bin/env python3
"""Turns Google Benchmark JSON files into the markdown table of results/bench/summary.md.

Usage: python3 bench/bench_table.py results/bench/fields.json [more.json ...] > results/bench/summary.md
"""
import json
import sys


def rows(path):
    data = json.load(open(path))
    ctx = data.get("context", {})
    for b in data["benchmarks"]:
        if b.get("error_occurred"):
            yield b["name"], "skipped: " + b.get("error_message", ""), "", ctx
            continue
        ips = b.get("items_per_second")
        t = b["real_time"] if b.get("time_unit") == "ns" else b["real_time"]
        rate = f"{ips:,.0f}" if ips else (f"{b['flops'] / 1e9:.1f} GFLOP/s" if "flops" in b else "")
        yield b["name"], rate, f"{t / 1e6:.3f}", ctx


def main():
    paths = sys.argv[1:]
    print("# Benchmarks\n")
    print("Command: `build/bench_fields --benchmark_out=results/bench/fields.json --benchmark_out_format=json` and "
          "`build/bench_kernels --benchmark_out=results/bench/kernels.json --benchmark_out_format=json`, then "
          "`python3 bench/bench_table.py " + " ".join(paths) + " > results/bench/summary.md`.\n")
    ctx_done = False
    ips = {}
    for p in paths:
        for b in json.load(open(p))["benchmarks"]:
            if b.get("items_per_second"):
                ips[b["name"].split("/iterations")[0]] = b["items_per_second"]
    for p in paths:
        for name, ips_s, ms, ctx in rows(p):
            if not ctx_done:
                print(f"Machine: {ctx.get('num_cpus')} CPUs at {ctx.get('mhz_per_cpu')} MHz, "
                      f"Vulkan device: {ctx.get('vulkan_device', 'n/a')}, run {ctx.get('date')}. "
                      "Items are samples (field) or frames (FK); wall time per iteration.\n")
                print("| benchmark | items/s | ms per iteration |\n|---|---|---|")
                ctx_done = True
            print(f"| {name} | {ips_s} | {ms} |")
    ratios(ips)


def ratios(ips):
    print("\n## Ratios\n")
    for op in ("BM_Field_Eval", "BM_Field_EvalGrad"):
        for batch in ("1024", "8192", "65536"):
            v, c = ips.get(f"{op}/vulkan/{batch}"), ips.get(f"{op}/cpu/{batch}")
            if v and c:
                print(f"* {op} at batch {batch}: vulkan / cpu = {v / c:.3f} (issue 4 floor for EvalGrad at 8192 on lavapipe: 0.08; "
                      "the median of several same-run ratios is in results/bench/vulkan_ratio.md)")
        r, c = ips.get(f"{op}/reference/1024"), ips.get(f"{op}/cpu/1024")
        if r and c:
            print(f"* {op} at batch 1024: cpu / reference = {c / r:.1f}")
    print("""
## What limits the lavapipe path

What the generated code of the layer shaders (`shaders/layer_tile.glsl`) was seen to do, read from
the JIT code under perf: lavapipe runs 8 invocations as one 256-bit SIMD program and multiplies and
adds separately (no fused multiply-add), so each multiply-add of a 4-sample x 8-row tile costs two
instructions before any load. Image loads of RGBA32F texels are gathered with eight 128-bit loads
and a transpose (about one instruction per float); storage-buffer loads are per-lane scalar loops
with a bounds test each (several times that), and subgroupBroadcast is a loop over the lanes
(subgroupShuffle by a constant is one broadcast). The 32 accumulators of a tile fill the register
file, so the products spill. Writes read back at once by the same invocation stall the loads
behind them, which is why the encoder alternates two texel columns. The fast CPU path it is
compared with runs at about two thirds of the FMA peak with 512-bit FMAs.""")


if __name__ == "__main__":
    main()
