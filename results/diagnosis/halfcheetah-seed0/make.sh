#!/bin/sh
# The floor-share check of HalfCheetah's three DARL rewards of Table 1 (seeds 0-2),
# from the repository root: `sh results/diagnosis/halfcheetah-seed0/make.sh [darl binary]`.
# Each reward (runs/compare/halfcheetah-learn/, made by `darl campaign run`) trains a
# fresh policy for 25 rounds in the gravity task of its seed, recorded; `darl ensemble
# members` then reads rounds 1, 10 and 25 back. About 1 min per seed on 2 cores.
set -e
DARL=${1:-runs/bin/darl}
OUT=results/diagnosis/halfcheetah-seed0
mkdir -p runs/diag-hc
for s in 0 1 2; do
  E=runs/compare/halfcheetah-learn/darl-i100-eta0.1464-s$s/reward.ensemble
  $DARL transfer --task halfcheetah --perturb gravity --reward $E --iters 25 --seed $s \
    --out runs/diag-hc/t$s > runs/diag-hc/t$s.log 2>&1
  $DARL ensemble members $E --run runs/diag-hc/t$s --rounds 1,10,25 --out runs/diag-hc/s$s \
    > /dev/null
  cp runs/diag-hc/t$s/transfer.json $OUT/transfer-s$s.json
  cp runs/diag-hc/s$s/members.json $OUT/members-s$s.json
  cp runs/diag-hc/s$s/members.png $OUT/members-s$s.png
  cp runs/compare/halfcheetah-learn/darl-i100-eta0.1464-s$s/learn.json $OUT/learn-s$s.json
done
