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
. results/diagnosis/learn_transfer.sh
learn_transfer "$D" $W $R hopper-gail-mb50-s0 hopper 0 --algo gail --ppo-minibatches 50
