#!/usr/bin/env bash
# The committed transfer comparisons: darl, gail, gail-e, airl-so, oracle and the
# transferred policy, seeds 0..n-1, 10,000-sample rounds. With BUDGET=paper (the
# default) every method gets the paper's 100 iterations and the fresh policies
# B = 100 rounds (results/transfer/<task>-<perturb>/); BUDGET=equal-steps reproduces
# the earlier comparisons (1M env steps for every method, B = 50;
# results/transfer/equal-steps/<task>-<perturb>/).
# Seed by seed over all four comparisons, so that an interrupted script has covered
# every comparison evenly. `darl compare` resumes: rerunning runs only what is missing.
# The run folders keep their checkpoints and recordings (--keep-run-files): the
# diagnoses (results/diagnosis/*/commands.sh, dynamics_check.sh) read them.
# Usage: [BUDGET=paper|equal-steps] deploy/bench/transfer_all.sh [path/to/darl] [seeds]
set -euo pipefail
DARL=${1:-target/release/darl}
SEEDS=${2:-3}
BUDGET=${BUDGET:-paper}
case $BUDGET in
  paper) B=100; RES=results/transfer ;;
  equal-steps) B=50; RES=results/transfer/equal-steps ;;
  *) echo "BUDGET must be paper or equal-steps" >&2; exit 2 ;;
esac
# The equal-steps comparisons were made with the paper's eta (then the default);
# DARL's default eta in HalfCheetah is 0.1464 since (src: learner/src/eta.rs).
eta_flag() {
  if [ "$BUDGET" = equal-steps ]; then
    case $1 in hopper) echo "--eta 0.2" ;; halfcheetah) echo "--eta 0.02" ;; esac
  fi
}
for n in $(seq 1 "$SEEDS"); do
  for task in hopper halfcheetah; do
    for perturb in gravity dof_damping; do
      nice -n 10 "$DARL" compare --task "$task" --perturb "$perturb" --algos darl,gail,gail-e,airl-so \
        --seeds "$n" --scale small --budget "$BUDGET" --transfer-rounds "$B" $(eta_flag "$task") --quiet --keep-run-files \
        --out "$RES/$task-$perturb" \
        --learn-dir "runs/compare/$task-learn" --runs-dir "runs/compare/$task-$perturb-$BUDGET-b$B"
    done
  done
done
