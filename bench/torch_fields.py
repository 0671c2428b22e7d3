#!/usr/bin/python3
"""The PyTorch side of the field-network comparison: builds the network of
docs/model-format.md from the model file with h5py, checks its values and input gradients against
nrmf's (build/field_values, reference and fast CPU paths), then times forward + input gradient (the best of 1 and all threads per batch).

Run (Debian's python3-torch and python3-h5py; PyTorch's Linear runs on OpenBLAS, whose core type
is named so the AVX-512 kernels are used: OPENBLAS_VERBOSE=2 shows what it picked; 0.3.21 on this
Zen 5 machine auto-detects Cooperlake, the same):
  OPENBLAS_CORETYPE=Cooperlake bench/torch_fields.py --out results/perf/torch.json
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np
import torch


class FieldNet(torch.nn.Module):
    def __init__(self, group):
        super().__init__()
        a = group.attrs
        self.joints, self.in_dim = int(a["joints"]), int(a["in_dim"])
        self.enc_out = int(a["enc_out"])
        beta = float(a["softplus_beta"])
        self.parents = [int(p) for p in group["parents"][()]]
        self.mean = torch.tensor(group["input_mean"][()], dtype=torch.float32)
        self.scale = torch.tensor(group["input_scale"][()], dtype=torch.float32)

        def linear(g):
            w = torch.tensor(g["W"][()], dtype=torch.float32)
            lin = torch.nn.Linear(w.shape[1], w.shape[0])
            with torch.no_grad():
                lin.weight.copy_(w)
                lin.bias.copy_(torch.tensor(g["b"][()], dtype=torch.float32))
            return lin

        self.enc1 = torch.nn.ModuleList(linear(group[f"enc1_{j:02d}"]) for j in range(self.joints))
        self.enc2 = torch.nn.ModuleList(linear(group[f"enc2_{j:02d}"]) for j in range(self.joints))
        layers = sorted(k for k in group.keys() if k.startswith("dec_"))
        self.dec = torch.nn.ModuleList(linear(group[k]) for k in layers)
        self.sp = torch.nn.Softplus(beta=beta, threshold=20)
        for p in self.parameters():
            p.requires_grad_(False)

    def forward(self, x):
        xn = (x - self.mean) / self.scale
        zeros = torch.zeros(x.shape[0], self.enc_out)
        h = [None] * self.joints
        for j in range(self.joints):
            parent = h[self.parents[j]] if self.parents[j] >= 0 else zeros
            u = torch.cat([xn[:, j, :], parent], dim=1)
            h[j] = self.sp(self.enc2[j](self.sp(self.enc1[j](u))))
        z = torch.cat(h, dim=1)
        for layer in self.dec:
            z = self.sp(layer(z))
        return z[:, 0]


def value_and_grad(net, x):
    x = x.detach().requires_grad_(True)
    f = net(x)
    (g,) = torch.autograd.grad(f.sum(), x)
    return f.detach(), g


def check(net, args, rng):
    """Largest differences to nrmf's reference and fast paths on inputs spread like the data."""
    n = 2048
    x = (net.mean.numpy() + net.scale.numpy() * rng.standard_normal((n, net.joints, net.in_dim))).astype(np.float32)
    f_t, g_t = value_and_grad(net, torch.from_numpy(x))
    f_t, g_t = f_t.numpy().astype(np.float64), g_t.numpy().astype(np.float64)
    out = {}
    with tempfile.TemporaryDirectory() as d:
        np.save(f"{d}/x.npy", x)
        for backend in ("reference", "cpu"):
            subprocess.run([args.values, args.model, args.field, backend, f"{d}/x.npy", f"{d}/f.npy", f"{d}/g.npy"], check=True)
            f_o, g_o = np.load(f"{d}/f.npy"), np.load(f"{d}/g.npy")
            # Relative to the sample's own scale: f near 0 and gradients of 1e-3 would otherwise
            # turn float rounding into large "relative" errors.
            f_rel = np.abs(f_t - f_o) / np.maximum(np.abs(f_o), 1e-2)
            g_scale = np.abs(g_o).reshape(n, -1).max(axis=1)
            g_rel = np.abs(g_t - g_o).reshape(n, -1).max(axis=1) / np.maximum(g_scale, 1e-6)
            out[backend] = {"max_value_rel": float(f_rel.max()), "max_grad_rel": float(g_rel.max()),
                            "mean_grad_rel": float(g_rel.mean())}
    return out


def time_batch(net, batch, rng, repeats=7, min_seconds=0.3):
    x = torch.from_numpy((net.mean.numpy() + net.scale.numpy() * rng.standard_normal((batch, net.joints, net.in_dim))).astype(np.float32))
    value_and_grad(net, x)
    calls = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(calls):
            value_and_grad(net, x)
        if time.perf_counter() - t0 >= min_seconds / 4:
            break
        calls *= 2
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            value_and_grad(net, x)
        samples.append((time.perf_counter() - t0) / calls)
    sec = float(np.median(samples))
    return {"batch": batch, "seconds_per_call": sec, "items_per_second": batch / sec, "calls_per_repeat": calls, "repeats": repeats}


def openblas_kernel():
    """The core OpenBLAS chose (or was told by OPENBLAS_CORETYPE) and its build configuration, read
    from the library the process loaded for PyTorch."""
    import ctypes
    for name in ("libopenblas.so.0", "libopenblasp.so.0", "libblas.so.3"):
        try:
            lib = ctypes.CDLL(name)
            lib.openblas_get_corename.restype = ctypes.c_char_p
            lib.openblas_get_config.restype = ctypes.c_char_p
            return {"library": name, "core": lib.openblas_get_corename().decode(), "config": lib.openblas_get_config().decode()}
        except (OSError, AttributeError):
            continue
    return {"library": "not OpenBLAS", "core": "unknown", "config": ""}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--model", default="models/nrmf.h5")
    p.add_argument("--field", default="pose", choices=["pose", "velocity", "acceleration"])
    p.add_argument("--values", default="build/field_values", help="nrmf's helper that writes values and gradients")
    p.add_argument("--threads", default=",".join(str(t) for t in sorted({1, os.cpu_count()})),
                   help="thread counts to try; each batch reports PyTorch's best")
    p.add_argument("--batches", default="1,64,512,1024,8192")
    p.add_argument("--out", required=True)
    args = p.parse_args()
    rng = np.random.default_rng(0)
    with h5py.File(args.model, "r") as f:
        net = FieldNet(f["fields"][args.field])
    agreement = check(net, args, rng)
    blas = openblas_kernel()
    print(f"OpenBLAS: {blas['library']}, core {blas['core']} ({blas['config']})", file=sys.stderr)
    ok = all(a["max_value_rel"] <= 1e-4 and a["max_grad_rel"] <= 1e-3 for a in agreement.values())
    timings = []
    for b in args.batches.split(","):
        tries = []
        for t in args.threads.split(","):
            torch.set_num_threads(int(t))
            tries.append(dict(time_batch(net, int(b), rng), threads=int(t)))
        best = max(tries, key=lambda r: r["items_per_second"])
        timings.append(dict(best, all_threads=tries))
    result = {
        "command": "OPENBLAS_CORETYPE=%s %s" % (os.environ.get("OPENBLAS_CORETYPE", "(unset)"), " ".join(sys.argv)),
        "torch": torch.__version__, "threads_tried": args.threads,
        "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE", ""), "openblas": blas, "field": args.field, "model": args.model,
        "agreement": agreement, "agrees": ok, "timings": timings,
    }
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(result, f, indent=2)
    print(json.dumps(result, indent=2))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
