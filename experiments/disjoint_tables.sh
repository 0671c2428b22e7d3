#!/bin/sh
# Every task table on the disjoint split's test part (docs/dataset.md), beside the validation-split
# tables in results/<task>/: each experiment with split=disjoint part=test writes
# results/<task>/disjoint/, then experiments/split_gap.py writes results/generalisation.md.
# Needs the disjoint model (experiments/hard_negative_model.sh build/disjoint/nrmf_disjoint.h5
# disjoint, or $NRMF_DISJOINT_MODEL). Usage: experiments/disjoint_tables.sh [PART] (test; tune to tune on)
set -e
cd "$(dirname "$0")/.."
part=${1:-test}
data=${NRMF_DATA:-../shared/data}
dir=disjoint
[ "$part" = test ] || dir=disjoint_$part
for run in "denoise 24" "fit2d 12" "inbetween 24" "partial 24" "scene 12" "generate 64"; do
  set -- $run
  echo "== $1 ($part part)" >&2
  build/$1_experiment $2 "$data" results/$1/$dir split=disjoint part=$part > /dev/null
done
[ "$part" = test ] && /usr/bin/python3 experiments/split_gap.py > /dev/null
exit 0
