#!/usr/bin/env bash
# Side-by-side sim throughput: `darl bench sim` (20 envs, one thread) against
# Gymnasium MuJoCo v4 (one env), task by task, interleaved so that both see the
# same machine load. Writes JSON lines to results/bench/sim.jsonl.
#   usage: deploy/bench/compare_sim.sh [/path/to/venv/with/gymnasium]
set -euo pipefail
venv=${1:-/tmp/gymvenv}
cd "$(dirname "$0")/../.."
cargo build --release -q -p darl-deploy
mkdir -p results/bench
out=results/bench/sim.jsonl
: > "$out"
for task in hopper walker2d halfcheetah ant; do
  "$venv/bin/python" deploy/bench/gymnasium_sim.py --steps 20000 --tasks "$task" 2>/dev/null | tail -n 1 >> "$out"
  ./target/release/darl bench sim --task "$task" --envs 20 --steps 200000 | tail -n 1 >> "$out"
done
cat "$out"
