#!/usr/bin/env bash
# The committed transfer comparisons (results/transfer/<task>-<perturb>/): small
# scale, darl, gail, gail-e, airl-so, oracle and the transferred policy, seeds 0..2.
# Seed by seed over all four comparisons, so that an interrupted script has covered
# every comparison evenly. `darl compare` resumes: rerunning runs only what is missing.
# Usage: deploy/bench/transfer_all.sh [path/to/darl] [seeds]
set -euo pipefail
DARL=${1:-target/release/darl}
SEEDS=${2:-3}
for n in $(seq 1 "$SEEDS"); do
  for task in hopper halfcheetah; do
    for perturb in gravity dof_damping; do
      "$DARL" compare --task "$task" --perturb "$perturb" --algos darl,gail,gail-e,airl-so \
        --seeds "$n" --scale small --quiet \
        --out "results/transfer/$task-$perturb" \
        --learn-dir "runs/compare/$task-learn" --runs-dir "runs/compare/$task-$perturb"
    done
  done
done
