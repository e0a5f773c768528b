#!/usr/bin/env bash
# Where a transfer round's time goes at paper scale (10,000 samples, 2 actors x 10
# envs, a reward server on the run's bus): `darl bench pipeline --reward` on the
# 100-member DARL and GAIL-E rewards and the 1-member GAIL reward of each robot that
# has them, seed 0 (the reward its B = 100 gravity comparison used); JSON lines to results/bench/transfer_round.jsonl (the last line
# of each run, with the command).
# Usage: deploy/bench/transfer_round.sh [path/to/darl] [rounds]
set -euo pipefail
DARL=${1:-target/release/darl}
ROUNDS=${2:-8}
OUT=results/bench/transfer_round.jsonl
mkdir -p results/bench
for task in hopper halfcheetah walker2d ant; do
  for algo in darl gail-e gail; do
    run=results/transfer/$task-gravity/runs/$algo-s0.json
    [ -f "$run" ] || continue
    ens=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["reward"])' "$run")
    [ -f "$ens" ] || continue
    cmd="$DARL bench pipeline --task $task --reward $ens --rounds $ROUNDS --out runs/bench-transfer-round"
    line=$($cmd | tail -1)
    echo "{\"algo\":\"$algo\",\"commit\":\"$($DARL --version | sed 's/.*(\(.*\))/\1/')\",\"command\":\"$cmd\",\"result\":$line}" | tee -a "$OUT"
  done
done
# The reference: a synthetic 100-member Hopper DARL ensemble on 10,000-pair queries
# against a GEMM of the same FLOPs, in the same window (gemm_fraction).
cmd="$DARL bench reward --task hopper --members 100 --pairs 10000 --requests 4"
echo "{\"algo\":\"synthetic\",\"commit\":\"$($DARL --version | sed 's/.*(\(.*\))/\1/')\",\"command\":\"$cmd\",\"result\":$($cmd | tail -1)}" | tee -a "$OUT"
