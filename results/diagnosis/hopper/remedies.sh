#!/usr/bin/env bash
# Does another form of Eq. 8-11 rescue DARL's paper-budget Hopper reward?
# (results/diagnosis/hopper/README.md, "Remedies tried"). The same members as Table 1's
# DARL Hopper rewards (runs/compare/hopper-learn/darl-i100-s<seed>, made by
# `darl campaign run results/transfer/campaign.toml`), reformed without relearning:
#   buffer: D_learner_i over a sample of the memory buffer R, not the member's own batch;
#   logit:  Eq. 8-10 in logit space (the first author's later code).
# Then Table 1's transfer (gravity, B = 200, the reward's seed), one JSON per run here.
set -euo pipefail
D=${1:-runs/bin/darl}
L=runs/compare/hopper-learn
W=runs/diagnosis/hopper-remedies
R=results/diagnosis/hopper/remedies
mkdir -p $W $R
for s in 0 1 2; do
  "$D" ensemble reform $L/darl-i100-s$s/reward.ensemble --d-learner buffer --out $W/buffer-s$s.ensemble > /dev/null
  "$D" ensemble reform $L/darl-i100-s$s/reward.ensemble --space logit --out $W/logit-s$s.ensemble > /dev/null
done
for s in 0 1 2; do
  for form in buffer logit; do
    [ -f $R/$form-s$s.json ] && continue
    "$D" transfer --task hopper --perturb gravity --reward $W/$form-s$s.ensemble --iters 200 --seed $s \
      --out $W/transfer-$form-s$s --quiet | tail -1 > $R/$form-s$s.json.tmp
    mv $R/$form-s$s.json.tmp $R/$form-s$s.json
  done
done
