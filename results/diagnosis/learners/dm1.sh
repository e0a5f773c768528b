#!/usr/bin/env bash
# One gradient step per discriminator update (--disc-minibatches 1) instead of a pass
# in 5 minibatches: does the reward it learns transfer better too? GAIL's run of
# commands.sh followed by Table 1's transfer (gravity, B = 200, seed 0;
# results/diagnosis/learn_transfer.sh); GAIL with it and 50 PPO minibatches (learning
# only: are the two together the paper's learning speed?); GAIL seeds 1 and 2, learning
# and transfer; then DARL with it, learning and transfer (not run yet: 5M env steps did
# not fit beside the rest in session 15), and DARL as the campaign reads the paper
# (5 minibatches) on the same CPU and binary, the like-for-like baseline.
# Usage: [ONLY=<run name>] results/diagnosis/learners/dm1.sh [path/to/darl]
set -euo pipefail
D=${1:-runs/bin/darl}
W=runs/diagnosis/learners
R=results/diagnosis/learners
mkdir -p $W $R
. results/diagnosis/learn_transfer.sh
learn_transfer "$D" $W $R gail-dm1-s0 hopper 0 --algo gail --disc-minibatches 1
if [ ! -f $R/learn-gail-dm1-ppo50-s0.json ]; then
  "$D" learn --task hopper --algo gail --seed 0 --disc-minibatches 1 --ppo-minibatches 50 \
    --out $W/gail-dm1-ppo50-s0 --quiet | tail -n 1 > $R/learn-gail-dm1-ppo50-s0.json.tmp
  mv $R/learn-gail-dm1-ppo50-s0.json.tmp $R/learn-gail-dm1-ppo50-s0.json
fi
learn_transfer "$D" $W $R gail-dm1-s1 hopper 1 --algo gail --disc-minibatches 1
learn_transfer "$D" $W $R gail-dm1-s2 hopper 2 --algo gail --disc-minibatches 1
learn_transfer "$D" $W $R darl-dm1-s0 hopper 0 --algo darl --disc-minibatches 1
learn_transfer "$D" $W $R darl-s0 hopper 0 --algo darl
