#!/usr/bin/env bash
# Table 1 of the paper on our four robots: gravity transfer, all eight adversarial
# methods plus the oracle and the transferred policy, paper budget for reward
# learning, B = 200 transfer rounds, seeds 0..n-1 (results/transfer/table1/<task>-gravity/).
# Seed by seed over the robots, so an interrupted campaign covers them evenly;
# `darl compare` resumes, so rerunning runs only what is missing. The learned rewards
# go to runs/compare/<task>-learn, shared with every other comparison of the robot.
# Once a comparison has finished, its runs' checkpoints and run.mcap (audited
# already) are deleted: a campaign keeps 3 GB of run folders instead of 100+.
# Usage: deploy/bench/table1.sh [path/to/darl] [seeds] [tasks]
set -uo pipefail
DARL=${1:-target/release/darl}
SEEDS=${2:-3}
TASKS=${3:-walker2d ant hopper halfcheetah}
B=200
ALGOS=darl,gail,gail-b,gail-dac,gail-e,vail,airl-sa,airl-so
for n in $(seq 1 "$SEEDS"); do
  for task in $TASKS; do
    echo "== $(date -u +%FT%TZ) $task gravity seeds 0..$n B=$B"
    nice -n 10 "$DARL" compare --task "$task" --perturb gravity --algos "$ALGOS" \
      --seeds "$n" --scale small --budget paper --transfer-rounds "$B" --quiet \
      --out "results/transfer/table1/$task-gravity" \
      --learn-dir "runs/compare/$task-learn" --runs-dir "runs/compare/$task-gravity-paper-b$B" \
      || echo "!! $task seeds 0..$n failed (rc $?)"
    find "runs/compare/$task-learn" "runs/compare/$task-gravity-paper-b$B" -name checkpoints -type d -prune -exec rm -rf {} + 2>/dev/null
    find "runs/compare/$task-learn" "runs/compare/$task-gravity-paper-b$B" -name run.mcap -delete 2>/dev/null
  done
done
