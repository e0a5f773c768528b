#!/usr/bin/env bash
# Ant's DARL at two more MI weights, 20 iterations (1M env steps), seed 0, beside the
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
python3 deploy/bench/diagnosis_ant_eta.py
