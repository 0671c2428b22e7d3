#!/bin/sh
# The oracle-coverage model, trained exactly as the shipped model
# (results/fields/training.json: the plain recipe with the task states of
# experiments/hard_negative_model.sh in its temporal fields) but with the validation trials'
# states inside D. The task experiments add its rows when build/oracle/nrmf_oracle.h5 exists (or
# $NRMF_ORACLE_MODEL).
set -e
cd "$(dirname "$0")/.."
mkdir -p build/oracle
exec build/nrmf train --out build/oracle/nrmf_oracle.h5 --samples 300000 --steps 6000 --batch 2048 --seed 0 --trajectory-steps 0 --denoiser-steps 0 --oracle-coverage \
  --task-states build/hard/mined_r1.h5 --task-states build/hard/mined_r2.h5 --task-state-fields velocity,acceleration \
  --metrics-out build/oracle/training.json "$@"
