#!/usr/bin/env bash
# The paper's Fig. 4 check (results/transfer/dynamics-check/): DARL on halfcheetah
# learned with the paper's eta and with eta = 0 (same scale as the comparisons:
# 20 iterations x 5 rounds = 1M env steps), scoring episodes of the oracle policies
# trained in the gravity transfer task (seed 0 of
# results/transfer/equal-steps/halfcheetah-gravity, run by
# BUDGET=equal-steps deploy/bench/transfer_all.sh) at 7 gravities.
# Usage: deploy/bench/dynamics_check.sh [path/to/darl]
set -euo pipefail
DARL=${1:-target/release/darl}
L=runs/compare/halfcheetah-learn
[ -f "$L/darl-eta0-s0/reward.ensemble" ] ||
  "$DARL" learn --task halfcheetah --algo darl --scale paper --iterations 20 --eta 0 --seed 0 \
    --quiet --out "$L/darl-eta0-s0"
O=runs/compare/halfcheetah-gravity-equal-steps-b50/oracle-s0
while [ ! -f $O/transfer.json ]; do sleep 20; done
"$DARL" dynamics-check --task halfcheetah --run $O \
  --with-mi "$L/darl-i20-s0/reward.ensemble" --without-mi "$L/darl-eta0-s0/reward.ensemble" \
  --gravities 7 --episodes 16 --out results/transfer/dynamics-check
