#!/usr/bin/env bash
# The Hopper diagnosis of the paper-budget comparison (results/diagnosis/hopper/README.md).
# Needs the learned rewards and seed-0/1 transfer runs of
# `deploy/bench/transfer_all.sh runs/bin/darl 3` (runs/compare/hopper-*), plus two
# extra DARL rewards learned here. No transfer run of its own: every figure is read
# from recorded pairs.
set -euo pipefail
D=${1:-runs/bin/darl}
L=runs/compare/hopper-learn
T=runs/compare/hopper-gravity-paper-b100
R=results/diagnosis/hopper
mkdir -p runs/diagnosis/hopper-learn
# DARL at 20 iterations (1M env steps, the equal-steps budget) and at 100 iterations with eta = 0.
[ -f runs/diagnosis/hopper-learn/i20-s0/learn.json ] || "$D" learn --task hopper --algo darl --iterations 20 --seed 0 --out runs/diagnosis/hopper-learn/i20-s0 --quiet
[ -f runs/diagnosis/hopper-learn/eta0-s0/learn.json ] || "$D" learn --task hopper --algo darl --iterations 100 --eta 0 --seed 0 --out runs/diagnosis/hopper-learn/eta0-s0 --quiet
# Per-member anchors and floor shares on the fresh policies' recorded rounds.
"$D" ensemble members $L/darl-i100-s0/reward.ensemble --run $T/darl-s0 --rounds 1,25,50,100 --out /tmp/members-darl | tail -1 > $R/members_darl_s0.json
"$D" ensemble members $L/gail-e-i100-s0/reward.ensemble --run $T/gail-e-s0 --rounds 1,25,50,100 --out /tmp/members-gaile | tail -1 > $R/members_gail-e_s0.json
# Rewards against forward velocity (obs feature 5) on both fresh policies' pairs.
for s in 0 1; do
  extra=()
  [ "$s" = 0 ] && extra=(--reward darl-i20=runs/diagnosis/hopper-learn/i20-s0/reward.ensemble --reward darl-eta0=runs/diagnosis/hopper-learn/eta0-s0/reward.ensemble)
  "$D" ensemble by-feature --reward darl=$L/darl-i100-s$s/reward.ensemble --reward gail-e=$L/gail-e-i100-s$s/reward.ensemble "${extra[@]}" \
    --data $T/darl-s$s:1,25,50,100 --data $T/gail-e-s$s:1,25,50,100 \
    --feature 5 --feature-name "forward velocity (m/s)" --bin-width 0.5 --out $R/reward_vs_velocity_s$s > /dev/null
done
