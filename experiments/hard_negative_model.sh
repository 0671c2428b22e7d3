#!/bin/sh
# Issue 14: the hard-negative model chain (docs/field-targets.md "Task states"). Round 0 is the
# plain model (the shipped recipe); each round mines the states denoise and fit2d write with the
# previous round's model on training clips, and trains the same recipe with every round's states.
# Usage: experiments/hard_negative_model.sh [ROUNDS]   (default 2; about 25 min a round here)
set -e
cd "$(dirname "$0")/.."
rounds=${1:-2}
dir=build/hard
mkdir -p $dir
recipe="--samples 300000 --steps 6000 --batch 2048 --seed 0 --cache $dir/default.targets.h5"
[ -f $dir/r0.h5 ] || build/nrmf train --out $dir/r0.h5 $recipe --metrics-out $dir/r0.json
states=""
r=1
while [ $r -le "$rounds" ]; do
  # Round 1 mined without the window prior's set (it was added in round 2); kept so the chain
  # reproduces the shipped model.
  if [ $r -eq 1 ]; then sets="pose,velocity,acceleration;pose;velocity;acceleration;none"; else sets=""; fi
  [ -f $dir/mined_r$r.h5 ] || /usr/bin/python3 experiments/mine_task_states.py $dir/mined_r$r.h5 --model $dir/r$((r - 1)).h5 \
    --seed $((r - 1)) ${sets:+--priors "$sets"}
  states="$states --task-states $dir/mined_r$r.h5"
  [ -f $dir/r$r.h5 ] || build/nrmf train --out $dir/r$r.h5 $recipe $states --metrics-out $dir/r$r.json
  r=$((r + 1))
done
echo "hard_negative_model: $dir/r$rounds.h5"
