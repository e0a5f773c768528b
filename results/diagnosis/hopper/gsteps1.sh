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
. results/diagnosis/learn_transfer.sh
for s in 0 1 2; do
  learn_transfer "$D" $W $R hopper-g1-s$s hopper $s --algo darl --g-steps 1
done
