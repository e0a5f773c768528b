#!/usr/bin/env bash
# The rapier-to-MuJoCo test, in a throwaway venv outside the project ($VENV, made here
# from PyPI: gymnasium[mujoco] 1.x, matplotlib, stable-baselines3 with PyTorch, and
# this checkout's darl-reward package), into results/cross-engine/:
#   layout  the observation-layout check (layout_check.py);
#   train   SB3 PPO on Hopper-v4 and HalfCheetah-v4 for $STEPS env steps (default 1M)
#           on the DARL, GAIL-E and GAIL rewards of our paper-protocol comparisons
#           (the reward each results/transfer/<task>-gravity seed used) and on the true
#           reward, seeds 0..$SEEDS-1 (a reward a fresh checkout lacks is learned again
#           first, seeded); a run whose JSON exists is skipped, one with a checkpoint
#           goes on from it (test_resume.py first checks that this is exact);
#   report  summary.md/json and learning_curves.png from the runs there are.
# Usage: deploy/cross_engine/run.sh [path/to/darl] [layout|train|report|all]
set -euo pipefail
DARL=${1:-target/release/darl}
WHAT=${2:-layout}
VENV=${VENV:-/tmp/darl-mujoco-venv}
STEPS=${STEPS:-1000000}
SEEDS=${SEEDS:-3}
OUT=results/cross-engine
py="$VENV/bin/python"
if [ ! -x "$py" ] || ! "$py" -c "import gymnasium, mujoco, matplotlib, stable_baselines3" 2>/dev/null; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q --disable-pip-version-check "gymnasium[mujoco]==1.*" matplotlib stable-baselines3
fi
# This checkout's package with its dependencies (iceoryx2, numpy), then the package
# itself afresh (its version does not change with its files).
"$VENV/bin/pip" install -q --disable-pip-version-check reward-server/python
"$VENV/bin/pip" install -q --disable-pip-version-check --force-reinstall --no-deps reward-server/python
case $WHAT in layout|all) "$py" deploy/cross_engine/layout_check.py --darl "$DARL" --out $OUT ;; esac
case $WHAT in train|all)
  # A run cut off (a session's end) goes on from its checkpoint: check first, on a
  # short oracle run, that going on gives exactly what an uninterrupted run gives.
  "$py" deploy/cross_engine/test_resume.py
  mkdir -p $OUT/runs
  for seed in $(seq 0 $((SEEDS - 1))); do
    for task in hopper halfcheetah; do
      for reward in true darl gail-e gail; do
        run=$OUT/runs/$task-$reward-s$seed
        [ -f "$run.json" ] && continue
        if [ "$reward" = true ]; then ens=true; else
          ens=$("$py" -c 'import json,sys; print(json.load(open(sys.argv[1]))["reward"])' \
            results/transfer/$task-gravity/runs/$reward-s$seed.json)
          # The rewards are not committed (runs/ is not): a fresh checkout learns the
          # one this run needs again, seeded, into the folder the JSON names (on
          # another CPU it is another reward: results/transfer/README.md).
          [ -f "$ens" ] || "$DARL" compare --task $task --perturb gravity --algos $reward \
            --seeds $SEEDS --only-seed $seed --scale paper --learn-only --quiet > /dev/null
          [ -f "$ens" ] || { echo "$ens is missing after darl compare --learn-only" >&2; exit 1; }
        fi
        nice -n 10 "$py" deploy/cross_engine/train.py --task $task --reward "$ens" --seed $seed \
          --steps $STEPS --darl "$DARL" --out "$run"
      done
    done
  done ;;
esac
case $WHAT in report|train|all) "$py" deploy/cross_engine/report.py $OUT ;; esac
