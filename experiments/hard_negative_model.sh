#!/bin/sh
# The shipped model's hard-negative chain (docs/field-targets.md "Task states"). r0 is
# the plain recipe; round r mines the states denoise and fit2d write with r(r-1) on training
# clips and trains the recipe with every round's states. The shipped model takes the task states
# of rounds 1 and 2 in its velocity and acceleration fields only: with them the pose field made
# denoising worse (docs/changelog.md), so it is the plain recipe's. The last model alone trains the
# trajectory field (4,000 steps, 7 minutes; the same as build/add_trajectory_field IN OUT steps=4000
# on a model made before it).
# Usage: experiments/hard_negative_model.sh [OUT] [SPLIT]   (about an hour here)
#   OUT: default models/nrmf.h5 (SPLIT trials) or build/disjoint/nrmf_disjoint.h5 (SPLIT disjoint:
#   the same recipe on the disjoint split's train part, mined there too; docs/dataset.md).
set -e
cd "$(dirname "$0")/.."
split=${2:-trials}
case $split in
  trials) dir=build/hard; default_out=models/nrmf.h5 ;;
  disjoint) dir=build/hard-disjoint; default_out=build/disjoint/nrmf_disjoint.h5 ;;
  *) echo "hard_negative_model.sh: SPLIT must be trials or disjoint" >&2; exit 2 ;;
esac
out=${1:-$default_out}
mkdir -p $dir "$(dirname "$out")"
recipe="--samples 300000 --steps 6000 --batch 2048 --seed 0 --cache $dir/default.targets.h5 --split $split"
[ -f $dir/r0.h5 ] || build/nrmf train --out $dir/r0.h5 $recipe --trajectory-steps 0 --denoiser-steps 0 --metrics-out $dir/r0.json
# Round 1 mined without the default (window) prior set, added from round 2 on.
[ -f $dir/mined_r1.h5 ] || /usr/bin/python3 experiments/mine_task_states.py $dir/mined_r1.h5 --model $dir/r0.h5 --seed 0 \
  --split $split --priors "pose,rotation,velocity,acceleration;pose,rotation;velocity;acceleration;none"
[ -f $dir/r1.h5 ] || build/nrmf train --out $dir/r1.h5 $recipe --trajectory-steps 0 --denoiser-steps 0 --task-states $dir/mined_r1.h5 --metrics-out $dir/r1.json
[ -f $dir/mined_r2.h5 ] || /usr/bin/python3 experiments/mine_task_states.py $dir/mined_r2.h5 --model $dir/r1.h5 --seed 1 --split $split
build/nrmf train --out "$out" $recipe --trajectory-steps 4000 --denoiser-steps 3000 --task-states $dir/mined_r1.h5 --task-states $dir/mined_r2.h5 \
  --task-state-fields velocity,acceleration --metrics-out $dir/final.json
if [ "$out" = models/nrmf.h5 ]; then cp $dir/final.json results/fields/training.json; fi
if [ "$split" = disjoint ]; then cp $dir/final.json results/fields/training_disjoint.json; fi
