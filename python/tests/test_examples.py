"""The Python examples run as a user runs them and show what they claim: the
denoised clip is nearer the truth than the noisy one, the plot is written, and the PyTorch loop
with the pose field as a prior ends nearer the field's zero-level set and the truth."""
import json
import os
import re
import subprocess
import sys

from conftest import SOURCE

EXAMPLES = os.path.join(SOURCE, "examples", "python")


def run(script, *args):
    r = subprocess.run([sys.executable, os.path.join(EXAMPLES, script), *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_denoise_plot(tmp_path):
    out = run("denoise_plot.py", "--out", tmp_path / "d.png")
    noisy, clean = map(float, re.search(r"noisy ([\d.]+) mm, denoised ([\d.]+) mm", out).groups())
    assert clean < 0.5 * noisy
    assert (tmp_path / "d.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_prior_fit(tmp_path):
    run("prior_fit.py", "--json", tmp_path / "r.json")
    r = json.load(open(tmp_path / "r.json"))
    assert r["pose_field_fitted"] < 0.2 * r["pose_field_noisy"]
    assert r["angle_error_fitted_deg"] < r["angle_error_noisy_deg"]
