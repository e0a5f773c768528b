#!/usr/bin/env bash
# Ant's DARL at four more MI weights, 20 iterations (1M env steps), seed 0, beside the
# campaign's default-eta run (runs/compare/ant-learn/darl-i100-s0); then the table.
# Usage: deploy/bench/diagnosis_ant_eta.sh [path/to/darl]
set -euo pipefail
DARL=${1:-runs/bin/darl}
mkdir -p runs/diagnosis/ant-eta
for eta in 0.005 0 0.02 0.05; do
  [ -f runs/diagnosis/ant-eta/eta$eta-s0/learn.json ] && continue
  nice -n 10 "$DARL" learn --task ant --algo darl --iterations 20 --seed 0 --eta $eta \
    --out runs/diagnosis/ant-eta/eta$eta-s0 --quiet
done
# The eta = 0.005 reward (20 members) in the gravity transfer task, B = 200, as Table 1's.
t=runs/diagnosis/ant-eta/transfer-eta0.005-s0
[ -f $t/transfer.json ] || nice -n 10 "$DARL" transfer --task ant --perturb gravity \
  --reward runs/diagnosis/ant-eta/eta0.005-s0/reward.ensemble --iters 200 --seed 0 --out $t --quiet
python3 deploy/bench/diagnosis_ant_eta.py
