#!/usr/bin/env bash
# The reward-server table of docs/rewards.md: `darl bench reward` for m in {1,20,100,400,1000},
# n in {128,10000}, k in {1,4} (release build). One JSON summary line per cell.
# Usage: deploy/bench/reward_table.sh > results/bench/reward.jsonl
#   env: TASK (default hopper), MEMBERS (default "1 20 100 400 1000"); the Humanoid rows:
#   TASK=humanoid MEMBERS=100 deploy/bench/reward_table.sh > results/bench/reward_humanoid.jsonl
set -euo pipefail
darl=${DARL:-target/release/darl}
for m in ${MEMBERS:-1 20 100 400 1000}; do
  for n in 128 10000; do
    for k in 1 4; do
      if [ "$n" = 128 ]; then r=40; else r=3; fi
      "$darl" bench reward --task "${TASK:-hopper}" --members "$m" --pairs "$n" --clients "$k" --requests "$r" | tail -1
    done
  done
done
