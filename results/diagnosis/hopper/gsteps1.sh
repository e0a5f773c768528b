#!/usr/bin/env bash
# Is it the strong learner? (results/diagnosis/hopper/README.md, "Remedies tried").
# DARL with g_steps 1 (GAIL-E's schedule: 100 iterations of one PPO round, 1M env
# steps) instead of the paper's 5, so that its learner, like GAIL-E's, stays far from
# the expert and its members are trained against weak policies; the paper's η, MI term
# and ensemble otherwise. Then Table 1's transfer (gravity, B = 200, the reward's seed).
set -euo pipefail
D=${1:-runs/bin/darl}
W=runs/diagnosis/gsteps1
R=results/diagnosis/hopper/gsteps1
mkdir -p $W $R
for s in 0 1 2; do
  run=hopper-g1-s$s
  [ -f $R/$run.json ] && continue
  [ -f $W/$run/learn.json ] || "$D" learn --task hopper --algo darl --iterations 100 --g-steps 1 --seed $s --out $W/$run --quiet
  cp $W/$run/learn.json $R/$run-learn.json
  "$D" transfer --task hopper --perturb gravity --reward $W/$run/reward.ensemble --iters 200 --seed $s \
    --out $W/transfer-$run --quiet | tail -1 > $R/$run.json.tmp
  mv $R/$run.json.tmp $R/$run.json
done
