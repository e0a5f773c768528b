#!/usr/bin/env bash
# Side-by-side sim throughput: `darl bench sim` (20 envs, one thread) against
# Gymnasium MuJoCo v4 (one env), task by task, interleaved over rounds so that both
# see the same machine load; with a second darl binary (say, a build without a
# physics patch) that one runs in the same rounds too. JSON lines, each with its
# round, engine and binary's commit, go to results/bench/sim.jsonl (replaced).
# Gymnasium comes from PyPI into a throwaway venv outside the project ($VENV, made here).
#   usage: deploy/bench/compare_sim.sh [path/to/darl] [rounds] [path/to/baseline-darl]
#   env: TASKS (default "hopper walker2d halfcheetah ant"), OUT (default results/bench/sim.jsonl)
set -euo pipefail
cd "$(dirname "$0")/../.."
DARL=${1:-target/release/darl}
ROUNDS=${2:-3}
BASE=${3:-}
VENV=${VENV:-/tmp/gymvenv}
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c "import gymnasium, mujoco" 2>/dev/null; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q "gymnasium[mujoco]==1.*"
fi
commit() { "$1" --version | sed 's/.*(\(.*\))/\1/'; }
mkdir -p results/bench
out=${OUT:-results/bench/sim.jsonl}
: > "$out"
for r in $(seq 1 "$ROUNDS"); do
  for task in ${TASKS:-hopper walker2d halfcheetah ant}; do
    echo "{\"round\":$r,\"engine\":\"gymnasium\",\"result\":$("$VENV/bin/python" deploy/bench/gymnasium_sim.py --steps 20000 --tasks "$task" 2>/dev/null | tail -n 1)}" >> "$out"
    echo "{\"round\":$r,\"engine\":\"darl\",\"commit\":\"$(commit "$DARL")\",\"result\":$("$DARL" bench sim --task "$task" --envs 20 --steps 200000 | tail -n 1)}" >> "$out"
    if [ -n "$BASE" ]; then
      echo "{\"round\":$r,\"engine\":\"darl-baseline\",\"commit\":\"$(commit "$BASE")\",\"result\":$("$BASE" bench sim --task "$task" --envs 20 --steps 200000 | tail -n 1)}" >> "$out"
    fi
  done
done
python3 deploy/bench/sim_table.py "$out"
