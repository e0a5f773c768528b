#!/usr/bin/env bash
# DARL at the paper's η × transition loss kept in our state space (learner/src/eta.rs's
# rule, which HalfCheetah and Ant use) on Hopper and Walker2d, where Table 1 used the
# paper's η (results/diagnosis/hopper/README.md, "The η rule on Hopper and Walker2d").
# Our transition loss, the mean `transition_mse` over the 100 iterations of seed 0 of
# Table 1's DARL run (runs/compare/<task>-learn/darl-i100-s0): Hopper 1.0679, Walker2d
# 1.5079; the paper's: 1.678 and 4.410. So η = 0.2 × 1.678 / 1.0679 = 0.3143 (Hopper)
# and 0.1 × 4.410 / 1.5079 = 0.2925 (Walker2d). Learned under the paper's protocol
# (100 iterations), then Table 1's transfer (gravity, B = 200, the reward's seed).
set -euo pipefail
D=${1:-runs/bin/darl}
W=runs/diagnosis/eta-rule
R=results/diagnosis/hopper/eta-rule
mkdir -p $W $R
. results/diagnosis/learn_transfer.sh
for te in walker2d:0.2925 hopper:0.3143; do
  task=${te%%:*} eta=${te##*:}
  for s in 0 1 2; do
    learn_transfer "$D" $W $R $task-eta$eta-s$s $task $s --algo darl --eta $eta
  done
done
