#!/usr/bin/env bash
# One full PPO update on Hopper-sized nets, ours (`darl bench nn --threads t`) against
# PyTorch CPU (deploy/bench/ppo_torch.py, the same shapes and work), at 1 and 2 threads,
# interleaved over 3 rounds in one window; JSON lines appended to results/bench/ppo.jsonl.
# PyTorch comes from PyPI into a throwaway venv outside the project ($VENV, made here).
# Usage: deploy/bench/compare_ppo.sh [path/to/darl] [rounds]
set -euo pipefail
DARL=${1:-target/release/darl}
ROUNDS=${2:-3}
VENV=${VENV:-/tmp/darl-torch-venv}
OUT=results/bench/ppo.jsonl
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c "import torch, numpy" 2>/dev/null; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q torch numpy
fi
commit=$($DARL --version | sed 's/.*(\(.*\))/\1/')
mkdir -p results/bench
for r in $(seq 1 "$ROUNDS"); do
  for t in 1 2; do
    echo "{\"round\":$r,\"engine\":\"darl\",\"commit\":\"$commit\",\"result\":$($DARL bench nn --threads $t --reps 20 | tail -1)}" | tee -a "$OUT"
    echo "{\"round\":$r,\"engine\":\"pytorch\",\"result\":$("$VENV/bin/python" deploy/bench/ppo_torch.py --threads $t)}" | tee -a "$OUT"
  done
done
