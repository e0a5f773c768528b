#!/usr/bin/env bash
# The learners with 10× the paper's PPO updates (50 minibatches a pass): does GAIL's
# learner then imitate as the paper's does, and does its reward transfer differently?
# (results/diagnosis/ppo-updates/README.md). GAIL on Hopper under the paper's protocol
# otherwise (100 iterations, 1M env steps), then Table 1's transfer (gravity, B = 200,
# the reward's seed; the transfer's own PPO keeps the paper's 5 minibatches).
set -euo pipefail
D=${1:-runs/bin/darl}
W=runs/diagnosis/ppo-updates
R=results/diagnosis/ppo-updates
mkdir -p $W $R
for s in 0; do
  run=hopper-gail-mb50-s$s
  [ -f $R/$run.json ] && continue
  [ -f $W/$run/learn.json ] || "$D" learn --task hopper --algo gail --iterations 100 --ppo-minibatches 50 --seed $s --out $W/$run --quiet
  cp $W/$run/learn.json $R/$run-learn.json
  "$D" transfer --task hopper --perturb gravity --reward $W/$run/reward.ensemble --iters 200 --seed $s \
    --out $W/transfer-$run --quiet | tail -1 > $R/$run.json.tmp
  mv $R/$run.json.tmp $R/$run.json
done
