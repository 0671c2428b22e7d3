#!/usr/bin/python3
"""One option of a task swept through its experiment program: for each value, the experiment's
full-NRMF row (MPJPE, Acc Err, seconds per clip) from its metrics.csv, as a markdown table that
names the command that made it. The sweeps behind the defaults that had no measured reason.

Usage: experiments/sweep.py TASK WINDOWS KEYS VALUES OUT [key=value ...]
  TASK: denoise, fit2d, partial or generate (build/TASK_experiment; partial reports both masks' hidden joints, generate
  the window denoiser's sampler from random starts: WINDOWS is then motions per seed set); KEYS: comma list of override keys set to the same
  value (stage1,stage2); VALUES: comma list; OUT: the markdown file; the rest go to every run.
"""
import csv
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from result_file import write_result  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FULL_ROW = {"denoise": "NRMF (pose + velocity + acceleration)", "fit2d": "NRMF (full)",
            "partial": "NRMF (pose + velocity + acceleration)",
            "generate": "the window denoiser, annealed sampling (`generate --sampler score`)"}


def partial_row(out_dir):
    """Hidden-joint MPJPE below 0.9 m and with the lower body hidden, Acc Err and seconds (their means)."""
    got = {}
    with open(os.path.join(out_dir, "metrics.csv")) as fh:
        for row in csv.DictReader(fh):
            if row["method"] == FULL_ROW["partial"]:
                got[row["mask"]] = row
    if len(got) != 2:
        raise SystemExit(f"sweep: no '{FULL_ROW['partial']}' rows for both masks in {out_dir}/metrics.csv")
    low, legs = got["below 0.9 m"], got["lower body"]
    return (float(low["mpjpe_hidden_mm"]), float(legs["mpjpe_hidden_mm"]),
            (float(low["acc_err"]) + float(legs["acc_err"])) / 2, (float(low["seconds"]) + float(legs["seconds"])) / 2)


def full_row(task, out_dir):
    if task == "partial":
        return partial_row(out_dir)
    if task == "generate":
        with open(os.path.join(out_dir, "metrics.csv")) as fh:
            for row in csv.DictReader(fh):
                if row["method"] == FULL_ROW[task]:
                    return tuple(float(row[k]) for k in ("fid", "fid_per_set_mean", "fid_per_set_error", "variance_ratio",
                                                         "mean_accel", "accel_ratio", "seconds"))
        raise SystemExit(f"sweep: no '{FULL_ROW[task]}' row in {out_dir}/metrics.csv")
    with open(os.path.join(out_dir, "metrics.csv")) as fh:
        for row in csv.DictReader(fh):
            if row["method"] == FULL_ROW[task] and row.get("frames", "90") == "90":
                return float(row["mpjpe_mm"]), float(row["acc_err"]), float(row["seconds"])
    raise SystemExit(f"sweep: no '{FULL_ROW[task]}' row in {out_dir}/metrics.csv")


def main():
    if len(sys.argv) < 6 or sys.argv[1] not in FULL_ROW:
        raise SystemExit(__doc__)
    task, windows, keys, values, out = sys.argv[1:6]
    extra = sys.argv[6:]
    data = os.environ.get("NRMF_DATA", os.path.join(ROOT, "..", "shared", "data"))
    rows = []
    for v in values.split(","):
        with tempfile.TemporaryDirectory() as tmp:
            cmd = [os.path.join(ROOT, "build", f"{task}_experiment"), windows, data, tmp]
            cmd += [f"{k}={v}" for k in keys.split(",")] + extra
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            rows.append((v,) + full_row(task, tmp))
    command = " ".join(["experiments/sweep.py"] + sys.argv[1:])
    where = "the validation split"
    if "split=disjoint" in extra:
        where = "the disjoint split's " + ("test part" if "part=test" in extra else "tuning part")
    lines = [f"# {task}: {keys} swept", "",
             f"Command: `{command}` ({windows} {'motions per seed set against' if task == 'generate' else 'windows of'} {where}; "
             "every other option at its default).", "",
             f"| {keys} | MPJPE (mm) | Acc Err (m/s^2) | seconds per clip |", "|---|---|---|---|"]
    if task == "partial":
        lines[-2:] = [f"| {keys} | hidden MPJPE, below 0.9 m (mm) | hidden MPJPE, lower body (mm) | Acc Err (m/s^2, mean) "
                      "| seconds per clip |", "|---|---|---|---|---|"]
    if task == "generate":
        lines[-2:] = [f"| {keys} | FID | FID per set | variance (x the data's) | joint accel (m/s^2) | accel (x the data's) "
                      "| seconds per motion |", "|---|---|---|---|---|---|---|"]
        lines += [f"| {v} | {r[0]:.3f} | {r[1]:.3f} ± {r[2]:.3f} | {r[3]:.2f} | {r[4]:.2f} | {r[5]:.2f} | {r[6]:.3f} |"
                  for v, *r in rows]
    else:
        lines += ["| " + " | ".join([v] + [f"{x:.2f}" for x in r[:-1]] + [f"{r[-1]:.3f}"]) + " |" for v, *r in rows]
    write_result(out, "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
