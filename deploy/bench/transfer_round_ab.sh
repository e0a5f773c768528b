#!/usr/bin/env bash
# Two builds of `darl` side by side on a transfer round (`darl bench pipeline --reward`,
# 10,000 samples, 2 actors x 10 envs and a reward server), interleaved (the machine is
# shared and its speed drifts: compare within a round, not across). JSON lines, each
# tagged with its build's commit and the command.
# Usage: deploy/bench/transfer_round_ab.sh OLD_DARL NEW_DARL TASK ENSEMBLE [rounds] >> results/bench/transfer_round_ab.jsonl
set -euo pipefail
old=$1 new=$2 task=$3 ens=$4 rounds=${5:-3}
for r in $(seq "$rounds"); do
  for b in "$old" "$new"; do
    commit=$("$b" --version | sed 's/.*(\(.*\))/\1/')
    cmd="$b bench pipeline --task $task --reward $ens --rounds 8 --out runs/bench-transfer-round-ab"
    echo "{\"round\":$r,\"commit\":\"$commit\",\"command\":\"$cmd\",\"result\":$($cmd | tail -1)}"
  done
done
