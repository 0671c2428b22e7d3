#!/usr/bin/python3
"""The validation-to-disjoint gap of each task's headline numbers: results/<task>/metrics.csv (the
trials split's validation trials, the shipped model) beside results/<task>/disjoint/metrics.csv
(the disjoint split's test part, the model trained without its subjects and styles), the disjoint
one first, with the relative change; a change over 15 % is flagged (docs/status.md explains it).

Usage: experiments/split_gap.py [--out results/generalisation.md]
"""
import argparse
import csv
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from result_file import write_result  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# task -> (row filter column and value or None, method, metric, label)
HEADLINES = {
    "denoise": [(("frames", "90"), "NRMF (pose + velocity + acceleration)", "mpjpe_mm", "MPJPE (mm)"),
                (("frames", "90"), "NRMF (pose + velocity + acceleration)", "acc_err", "Acc Err (m/s^2)"),
                (("frames", "90"), "NRMF (pose + velocity + acceleration)", "rot_err_deg", "rotation error, 17 joints (deg)"),
                (("frames", "90"), "gaussian smoothing (best sigma)", "mpjpe_mm", "best Gaussian smoothing, MPJPE (mm)")],
    "fit2d": [(None, "NRMF (full)", "mpjpe_mm", "MPJPE (mm)"), (None, "NRMF (full)", "pa_mpjpe_mm", "PA-MPJPE (mm)"),
              (None, "NRMF (full)", "acc_err", "Acc Err (m/s^2)")],
    "inbetween": [(("gap", g), m, k, f"gap {g}, {m}, {k.upper()}") for g in ("30", "45")
                  for m in ("NRMF (the three fields + the model's motion library)", "SLERP / LERP") for k in ("l2p", "npss")],
    "partial": [(("mask", "lower body"), "NRMF (pose + velocity + acceleration)", "mpjpe_all_mm", "lower body hidden, MPJPE (mm)"),
                (("mask", "lower body"), "NRMF (pose + velocity + acceleration)", "mpjpe_hidden_mm",
                 "lower body hidden, hidden joints' MPJPE (mm)")],
    "scene": [(None, "fit2d: NRMF + scene term", "mpjpe_mm", "fit2d + scene, MPJPE (mm)"),
              (None, "fit2d: NRMF + scene term", "non_collision", "fit2d + scene, non-collision")],
    "generate": [(None, "NRMF (projected integrator)", "fid", "FID"), (None, "NRMF (projected integrator)", "mean_accel", "mean joint accel (m/s^2)"),
                 (None, "the window denoiser, annealed sampling (`generate --sampler score`)", "fid", "FID, `--sampler score`")],
}


def value(path, where, method, metric):
    if not os.path.exists(path):
        return None
    with open(path) as fh:
        rows = csv.reader(fh)
        header = next(rows)
        m = header.index("method")
        for fields in rows:
            # The experiments write method names unquoted: the commas of a name give its parts back.
            extra = len(fields) - len(header)
            fields = fields[:m] + [",".join(fields[m:m + extra + 1])] + fields[m + extra + 1:]
            row = dict(zip(header, fields))
            if row.get("method") == method and (where is None or row.get(where[0]) == where[1]) and row.get(metric):
                return float(row[metric])
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "generalisation.md"))
    a = ap.parse_args()
    lines = ["# Generalisation: the disjoint split against the validation split", "",
             "Command: `experiments/split_gap.py`. Disjoint: the test part of `--split disjoint` (CMU subject 06, Bandai "
             "styles childish, giant and exhausted; docs/dataset.md) with the model trained on its train part "
             "(`results/<task>/disjoint/`). Validation: every eighth trial of each folder with the shipped model "
             "(`results/<task>/`). A change over 15 % is marked **; docs/status.md says why where it is known.", "",
             "| task | number | disjoint | validation | change |", "|---|---|---|---|---|"]
    for task, heads in HEADLINES.items():
        for where, method, metric, label in heads:
            d = value(os.path.join(ROOT, "results", task, "disjoint", "metrics.csv"), where, method, metric)
            v = value(os.path.join(ROOT, "results", task, "metrics.csv"), where, method, metric)
            if d is None or v is None:
                lines.append(f"| {task} | {label} | {'-' if d is None else f'{d:.4g}'} | {'-' if v is None else f'{v:.4g}'} | not run |")
                continue
            change = (d - v) / abs(v) if v else 0.0
            mark = " **" if abs(change) > 0.15 else ""
            lines.append(f"| {task} | {label} | {d:.4g} | {v:.4g} | {100 * change:+.1f} %{mark} |")
    write_result(a.out, "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
