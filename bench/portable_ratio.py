#!/usr/bin/env python3
"""The portable build (field kernel chosen at run time) against a native build
(-DNRMF_NATIVE=ON, -march=native) on the field kernel, alternating the two binaries RUNS times so
the machine's drift hits both alike; reports every run and the median ratio per benchmark.

Usage: cmake -S . -B build-native -G Ninja -DCMAKE_BUILD_TYPE=Release -DNRMF_NATIVE=ON \\
         -DNRMF_BUILD_TESTS=OFF -DNRMF_BUILD_EXPERIMENTS=OFF && cmake --build build-native --target bench_fields
       /usr/bin/python3 bench/portable_ratio.py build/bench_fields build-native/bench_fields [RUNS] > results/bench/portable.md
"""
import json
import statistics
import subprocess
import sys

FILTER = "BM_Field_(Eval|EvalGrad)/cpu/(64|8192)$"


def one_run(binary):
    out = subprocess.run([binary, f"--benchmark_filter={FILTER}", "--benchmark_format=json", "--benchmark_min_time=1"],
                         check=True, capture_output=True, text=True).stdout
    data = json.loads(out)
    return data["context"], {b["name"]: b["items_per_second"] for b in data["benchmarks"] if "items_per_second" in b}


def main():
    portable, native = sys.argv[1], sys.argv[2]
    runs = int(sys.argv[3]) if len(sys.argv) > 3 else 5
    rows = []
    for _ in range(runs):
        pc, p = one_run(portable)
        nc, n = one_run(native)
        rows.append((p, n))
    names = sorted(rows[0][0])
    print("# Portable build against the native build (field kernel)\n")
    print(f"Command: `/usr/bin/python3 bench/portable_ratio.py {portable} {native} {runs} > results/bench/portable.md` "
          f"(each run: `BIN --benchmark_filter='{FILTER}' --benchmark_min_time=1`, the two binaries alternating).\n")
    print(f"Machine: {pc.get('num_cpus')} CPUs at {pc.get('mhz_per_cpu')} MHz; kernel chosen by the portable build: "
          f"{pc.get('cpu_kernel')}, by the native one: {nc.get('cpu_kernel')}; first run {pc.get('date')}.\n")
    print("| benchmark | portable samples/s (median) | native samples/s (median) | portable / native per run | median |")
    print("|---|---|---|---|---|")
    worst = 1e9
    for name in names:
        ratios = [p[name] / n[name] for p, n in rows]
        med = statistics.median(ratios)
        worst = min(worst, med)
        print(f"| {name} | {statistics.median(p[name] for p, _ in rows):,.0f} | {statistics.median(n[name] for _, n in rows):,.0f} | "
              f"{' '.join(f'{r:.3f}' for r in ratios)} | {med:.3f} |")
    print(f"\nLowest median ratio {worst:.3f} (issue 17 floor: within 5 %, i.e. >= 0.95: {'met' if worst >= 0.95 else 'missed'}).")


if __name__ == "__main__":
    main()
