#!/usr/bin/env bash
# Two builds of `darl` side by side on the network kernels, interleaved (the machine is
# shared and its speed drifts: compare within a round, not across): `bench nn` (a
# policy training step, a full PPO update) and `bench layers` (a DARL member's forward
# at a reward query's 128 rows). JSON lines, each tagged with its build's commit.
# Usage: deploy/bench/nn_ab.sh OLD_DARL NEW_DARL [rounds] >> results/bench/nn_ab.jsonl
set -euo pipefail
old=$1 new=$2 rounds=${3:-3}
for r in $(seq "$rounds"); do
  for b in "$old" "$new"; do
    commit=$("$b" --version | sed 's/.*(\(.*\))/\1/')
    echo "{\"round\":$r,\"commit\":\"$commit\",\"bench\":\"nn\",\"result\":$("$b" bench nn --reps 20 | tail -1)}"
    echo "{\"round\":$r,\"commit\":\"$commit\",\"bench\":\"layers\",\"result\":$("$b" bench layers --reps 400 | tail -1)}"
  done
done
