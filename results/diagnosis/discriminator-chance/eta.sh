#!/bin/sh
# HalfCheetah, DARL seed 0, the first 20 iterations of Algorithm 2 (the paper's
# protocol otherwise) at η = 0.1464 (the campaign's), 0.1, 0.07, 0.04, 0.02 (the
# paper's) and 0, from the repository root:
# `sh results/diagnosis/discriminator-chance/eta.sh [darl binary]`; 75-120 s each on
# 2 cores. Then make.py copies their statistics into eta/.
set -e
DARL=${1:-runs/bin/darl}
mkdir -p runs/diag-chance
for eta in 0.1464 0.1 0.07 0.04 0.02 0; do
  $DARL learn --task halfcheetah --algo darl --iterations 20 --seed 0 --eta $eta \
    --out runs/diag-chance/eta$eta-s0 --quiet > runs/diag-chance/eta$eta-s0.log 2>&1
done
