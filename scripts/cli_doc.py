#!/usr/bin/env python3
"""Writes docs/cli.md from the commands' own --help (run after changing a flag: scripts/cli_doc.py).
Cli.DocsListEveryFlag fails when the page misses a flag."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
NRMF = str(ROOT / "build" / "nrmf")
COMMANDS = [
    ("info", "What this build can do: version, backends, Vulkan devices, the model and the data directory.", "build/nrmf info"),
    ("convert", "Any supported motion → the canonical 22-joint body at 30 fps in metres (`docs/import.md`, `docs/formats.md`).",
     "build/nrmf convert --in ../shared/data/cmu/01_01.bvh --out walk.bvh --joints walk.npy\n"
     "build/nrmf convert --in subject.npz --skeleton SMPLH_NEUTRAL.npz --out subject.bvh"),
    ("dataset", "Every motion under the data directories → one HDF5 data set of canonical motions and their states (`docs/dataset.md`).",
     "build/nrmf dataset --out set.h5"),
    ("check", "Reads a file as the commands would and says what it holds or why it is unusable.", "build/nrmf check --in walk.npy"),
    ("train", "Trains the three fields and the trajectory field (`--trajectory-steps`, docs/method.md); progress with ETA on stderr, checkpoints beside OUT, resumable "
     "(`docs/field-targets.md`, `docs/model-format.md`).", "build/nrmf train --out models/mine.h5 --samples 300000 --steps 6000 --seed 0"),
    ("score", "Per-frame field values: `frame,pose,velocity,acceleration` (the last frames have no forward-difference "
     "velocity/acceleration).", "build/nrmf score --in walk.bvh --out scores.csv"),
    ("project", "RMF-Grad: every frame's pose projected onto the pose field's zero-level set.",
     "build/nrmf project --in walk.bvh --out projected.bvh --metrics-out project.json"),
    ("denoise", "Noisy joints → clean joints by test-time optimisation (IK initialisation, Stage I data + pose prior + "
     "smoothness, Stage II + velocity and acceleration priors).", "build/nrmf denoise --in nrmf-demo/noisy.npy --out clean.npy --bvh clean.bvh"),
    ("inbetween", "Fills frames START..END−1 (their values are ignored) and keeps all others.",
     "build/nrmf inbetween --in walk.bvh --gap 60:90 --out filled.bvh"),
    ("fit2d", "2-D keypoints and a pinhole camera → 3-D joints, starting from a per-frame 3-D estimate.",
     "build/nrmf fit2d --keypoints nrmf-demo/keypoints.npy --camera nrmf-demo/camera.json --init nrmf-demo/init.npy --out fit.npy"),
    ("generate", "K motions of N frames rolled out by the RMF-Integrator from random standing states projected onto the "
     "fields, kept upright on a supporting leg, the root following the planted feet; or, with `--sampler langevin`, sampled "
     "from the model's trajectory field by annealed Langevin dynamics, or with `--sampler score` from its window denoiser by "
     "the reverse-time SDE (the best FID, 21 frames or more), and the skeleton fitted to the sample (docs/method.md, "
     "trajectory fields and the score model).",
     "build/nrmf generate --frames 120 --count 4 --out gen.npy --bvh-prefix gen --report gen-report"),
    ("view", "An offline viewer page for any motions (BVH or joints .npy): side by side or overlaid, following the subject.",
     "build/nrmf view walk.bvh clean.npy --out view.html"),
    ("bench", "Every backend's throughput on one of the model's field networks (values, values + input gradients, the "
     "projection) at a list of batch sizes, with the ratio to the fast CPU path, GPU time from timestamps, and parity "
     "against the CPU reference on every cell (exit 1 when it fails; `docs/performance.md`).",
     "build/nrmf bench\nbuild/nrmf bench --field trajectory --backends cpu,vulkan --json bench.json"),
    ("benchmark denoise", "The AMASS denoising table on AMASS as its archives unpack (the SMPL+H release's `*_poses.npz`, the "
     "SMPL-X release's `*_stageii.npz`, HuMoR's processed `*_fps.npz`), split by sub-dataset, with Vtx from an SMPL-family body "
     "model; writes `OUT/summary.md`, `OUT/metrics.csv`, `OUT/windows.csv` and `OUT/config.json` (protocol, layouts and what "
     "differs from the paper: `docs/benchmarks.md`).",
     "build/nrmf benchmark denoise --amass ~/data/amass --body ~/models/smplx/SMPLX_NEUTRAL.npz --out results-amass\n"
     "build/nrmf benchmark denoise --amass ~/data/amass --split humor --protocol humor --out results-humor\n"
     "build/nrmf benchmark denoise --amass ~/data/amass --noise euler:5 --windows 100 --ablations --out results-rohm5"),
    ("benchmark fit2d", "3DPW's monocular fitting benchmark on 3DPW's sequence files as they unpack (Python 2 pickles, read "
     "through a restricted converter): COCO-18 keypoints, one camera per frame, VIBE's frame filter and metrics (MPJPE and "
     "PA-MPJPE on 14 LSP joints, MPVPE, Acc Err in mm/frame², Trans); the same four files (`docs/benchmarks.md`).",
     "build/nrmf benchmark fit2d --3dpw ~/data/3DPW --body ~/models/smpl/SMPL_NEUTRAL.npz --out results-3dpw\n"
     "build/nrmf benchmark fit2d --3dpw ~/data/3DPW --body ~/models/smpl/SMPL_NEUTRAL.npz --init ~/vibe-estimates --out results-3dpw-vibe"),
    ("benchmark inbetween", "LaFAN1's official in-betweening benchmark on LaFAN1's BVH files as `lafan1.zip` unpacks: the test "
     "actor's 65-frame windows, the zero-velocity and interpolation baselines beside the official expected ranges, NRMF "
     "in-betweened on the canonical body and put back on LaFAN1's rig, L2Q / L2P / NPSS per gap; the same four files "
     "(`docs/benchmarks.md`).",
     "build/nrmf benchmark inbetween --lafan1 ~/data/lafan1 --out results-lafan1\n"
     "build/nrmf benchmark inbetween --lafan1 ~/data/lafan1 --windows 200 --gaps 15,30 --ablations --out results-lafan1-ablations"),
    ("demo", "The main job (the README's first command): a report folder with every task on one motion.",
     "build/nrmf demo\nbuild/nrmf demo --in walk.bvh --out my-report"),
]
INTRO = """# The `nrmf` command

<!-- Written by scripts/cli_doc.py from the commands' --help; edit the script, not this page. -->

One executable, `build/nrmf`, with the subcommands below (DESIGN §4). Exit code 0 on success; 1 on
an input or runtime error with one line `nrmf: error: …` on stderr and no partial output; 2 on a
usage error. Every output is written to a temporary file and renamed into place.

Common flags (every command): `--model PATH` (default: the shipped `models/nrmf.h5`),
`--backend auto|cpu|vulkan` (or `NRMF_BACKEND`; `auto`: a GPU Vulkan device if there is one, else
the CPU path), `--vk-device INDEX|NAME` (or `NRMF_VK_DEVICE`), `--threads N` (0: all cores),
`--seed N` (`generate` without it draws one from the clock and prints it), `--quiet` (no progress,
no backend notices), `--metrics-out FILE.json` (timings per stage, iterations, energies,
convergence, version, seed, threads). Environment: `NRMF_DATA` (the data directory),
`NRMF_VK_VALIDATION=1` (Vulkan validation layer). Commands that read joints or motion take
`--units` and `--up`, commands that read BVH take `--map` (docs/import.md); every output path,
`--report` folders included, is checked before any work.

## Batch processing

`convert`, `score`, `project`, `denoise`, `inbetween` and `fit2d` (its `--keypoints`) accept a
folder (searched recursively) or a quoted glob as input; `--out` is then a folder that receives
one output per input, named after the input (`walk.bvh` → `OUT/walk.csv` for `score`). Secondary
outputs (`--joints`, `--bvh`) become folders too, and for `fit2d` `--init` and `--camera` may be
folders holding `X.npy` and `X.json` for each keypoint file `X.npy`. Outputs that exist are
skipped unless `--force`; a bad input is reported and passed over; the aggregate (per input: in,
out, status, error or metrics) goes to `OUT/metrics.json` or `--metrics-out`; the exit code is 1
if any input failed.

```sh
build/nrmf convert --in ../shared/data/cmu --out canon --joints canon-joints
build/nrmf score --in 'canon/*.bvh' --out scores
```

Long work shows progress on stderr: a bar with ETA when stderr is a terminal, a line every few
seconds otherwise (`train`, the optimisation tasks, batch runs).

The flag lists below are the commands' own `--help` (`Cli.DocsListEveryFlag` checks that this
page names every flag).
"""
out = [INTRO]
for name, what, example in COMMANDS:
    help_text = subprocess.run([NRMF, *name.split(), "--help"], capture_output=True, text=True, check=True).stdout.rstrip()
    out += [f"## `nrmf {name}`", "", what, "", "```sh", example, "```", "", "```", help_text, "```", ""]
(ROOT / "docs" / "cli.md").write_text("\n".join(out))
sys.exit(0)
