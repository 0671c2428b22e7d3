#!/usr/bin/python3
"""The Python module's speed: field evaluation through nrmf.Model against the C++
benchmark (build/bench_fields, same machine, same run) at batch 8192 and the call overhead at
batch 1, and nrmf.torch.FieldPrior forward + backward against the pure-PyTorch rebuild of the
network (bench/torch_fields.py). Writes a markdown table.

Run (after scripts/setup.sh):
  PYTHONPATH=build/python bench/python_fields.py --out results/bench/python.md
"""
import argparse
import importlib.util
import json
import os
import platform
import subprocess
import sys
import time

import h5py
import numpy as np
import torch

import nrmf
import nrmf.torch

from bench_report import write_report

HERE = os.path.dirname(os.path.abspath(__file__))


def best_time(fn, min_seconds=0.2, repeats=7):
    """Seconds per call: the best of `repeats` runs of enough calls to last min_seconds / 4."""
    fn()
    calls = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        if time.perf_counter() - t0 >= min_seconds / 4:
            break
        calls *= 2
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - t0) / calls)
    return best


def cpp_seconds(binary):
    """Seconds per call of BM_Field_Eval and BM_Field_EvalGrad on the cpu backend at batches 1 and 8192."""
    r = subprocess.run([binary, "--benchmark_filter=BM_Field_Eval(Grad)?/cpu/(1|8192)$", "--benchmark_format=json",
                        "--benchmark_repetitions=3", "--benchmark_report_aggregates_only=false"],
                       capture_output=True, text=True, check=True)
    out = {}
    for b in json.loads(r.stdout)["benchmarks"]:
        if b.get("run_type") != "iteration":
            continue
        name = b["run_name"]
        sec = b["real_time"] * {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b["time_unit"]]
        out[name] = min(out.get(name, float("inf")), sec)
    return out


def torch_network(model_path):
    spec = importlib.util.spec_from_file_location("torch_fields", os.path.join(HERE, "torch_fields.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    with h5py.File(model_path, "r") as f:
        return mod.FieldNet(f["fields"]["pose"])


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bench", default="build/bench_fields")
    p.add_argument("--out", required=True)
    args = p.parse_args()

    model = nrmf.Model.load()
    rng = np.random.default_rng(0)
    theta = rng.standard_normal((8192, 21, 4)).astype(np.float32)
    theta /= np.linalg.norm(theta, axis=-1, keepdims=True)
    theta[..., 0] = np.abs(theta[..., 0])  # stored quaternions have w >= 0 (as nrmf.states gives them)
    one = np.ascontiguousarray(theta[:1])

    # The C++ numbers before and after the Python ones, the better of each kept: the comparison
    # is against the C++ at its best in this run.
    cpp = cpp_seconds(args.bench)
    py = {
        "value_8192": best_time(lambda: model.pose(theta)),
        "grad_8192": best_time(lambda: model.pose(theta, grad=True, tangent=False)),
        "grad_tangent_8192": best_time(lambda: model.pose(theta, grad=True)),
        "value_1": best_time(lambda: model.pose(one)),
        "grad_1": best_time(lambda: model.pose(one, grad=True, tangent=False)),
    }
    for k, v in cpp_seconds(args.bench).items():
        cpp[k] = min(cpp[k], v)

    prior = nrmf.torch.FieldPrior("pose", model)
    net = torch_network(model.path)
    x = torch.from_numpy(theta)

    def prior_step():
        t = x.clone().requires_grad_(True)
        prior(t).sum().backward()

    def torch_step():
        t = x.clone().requires_grad_(True)
        net(t).sum().backward()

    torch_best = {}
    for threads in sorted({1, os.cpu_count()}):
        torch.set_num_threads(threads)
        torch_best[threads] = best_time(torch_step, min_seconds=1.0, repeats=5)
    torch.set_num_threads(os.cpu_count())
    prior_s = best_time(prior_step)
    torch_s = min(torch_best.values())

    c_val, c_grad = cpp["BM_Field_Eval/cpu/8192"], cpp["BM_Field_EvalGrad/cpu/8192"]
    rows = [
        ("values, batch 8192", 8192 / c_val, 8192 / py["value_8192"], c_val / py["value_8192"], ">= 0.95x"),
        ("values + input gradient, batch 8192", 8192 / c_grad, 8192 / py["grad_8192"], c_grad / py["grad_8192"], ">= 0.95x"),
        ("values + body-frame gradient, batch 8192", 8192 / c_grad, 8192 / py["grad_tangent_8192"], c_grad / py["grad_tangent_8192"],
         "(extra work: the tangent map)"),
    ]
    lines = [
        "# The Python module's speed (issue 16)",
        "",
        "Written by `PYTHONPATH=build/python bench/python_fields.py --out results/bench/python.md` on "
        f"{platform.processor() or platform.machine()} ({os.cpu_count()} cores), Python {platform.python_version()}, "
        f"PyTorch {torch.__version__}, nrmf {nrmf.__version__}; the shipped pose field, CPU backend. The C++ numbers are "
        "`build/bench_fields` (BM_Field_Eval, BM_Field_EvalGrad on the cpu backend) in the same run, the best of two "
        "rounds around the Python timings; every time is the best of 7 repeats. Inputs are unit "
        "quaternions with w >= 0, as nrmf stores them: float32 poses of that form are the field's input "
        "without a copy (others are converted, about 5 % more time at batch 8192).",
        "",
        "| field evaluation | C++ (samples/s) | Python (samples/s) | Python / C++ | floor |",
        "|---|---|---|---|---|",
    ]
    for name, c, pyv, ratio, floor in rows:
        lines.append(f"| {name} | {c:,.0f} | {pyv:,.0f} | {ratio:.3f}x | {floor} |")
    lines += [
        "",
        "| batch 1 | C++ (us) | Python (us) | call overhead (us) | floor |",
        "|---|---|---|---|---|",
        f"| value | {cpp['BM_Field_Eval/cpu/1'] * 1e6:.1f} | {py['value_1'] * 1e6:.1f} | "
        f"{(py['value_1'] - cpp['BM_Field_Eval/cpu/1']) * 1e6:.1f} | <= 20 |",
        f"| value + input gradient | {cpp['BM_Field_EvalGrad/cpu/1'] * 1e6:.1f} | {py['grad_1'] * 1e6:.1f} | "
        f"{(py['grad_1'] - cpp['BM_Field_EvalGrad/cpu/1']) * 1e6:.1f} | <= 20 |",
        "",
        "| forward + backward, batch 8192 | ms per call | samples/s | speed-up |",
        "|---|---|---|---|",
        f"| pure PyTorch network (best of {', '.join(f'{t} thread' + ('s' if t > 1 else '') for t in torch_best)}) | "
        f"{torch_s * 1e3:.1f} | {8192 / torch_s:,.0f} | 1x |",
        f"| nrmf.torch.FieldPrior | {prior_s * 1e3:.1f} | {8192 / prior_s:,.0f} | {torch_s / prior_s:.2f}x (floor >= 5x) |",
        "",
    ]
    text = "\n".join(lines)
    write_report(args.out, text)


if __name__ == "__main__":
    sys.exit(main())
