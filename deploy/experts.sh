#!/usr/bin/env bash
# Regenerates the shipped experts and demonstrations under data/experts/<task>/:
# PPO on the true reward (seed 0), the best deterministic-evaluation policy, its
# learning curve and metrics, 8 demonstration episodes (Humanoid 4), and a 5-episode evaluation.
#   usage: deploy/experts.sh [task ...]     (default: all nine tasks)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p darl-deploy
darl=./target/release/darl
tasks=("$@")
[ ${#tasks[@]} -gt 0 ] || tasks=(hopper walker2d halfcheetah ant humanoid energylim-hopper energylim-walker2d energylim-halfcheetah energylim-ant)
rounds() { case "$1" in *ant) echo 400 ;; humanoid) echo 200 ;; *) echo 300 ;; esac; }
# Humanoid: 4 demonstration episodes, not 8 (its 376-dim observations make 8 episodes 25 MB).
episodes() { case "$1" in humanoid) echo 4 ;; *) echo 8 ;; esac; }
# Energy-limited tasks charge 3|a|^2: with the default exploration noise (std 0.6) the
# noise alone costs more than staying alive earns, and PPO learns to fall at once.
# A smaller initial std (0.2) keeps exploration affordable; HalfCheetah, which
# cannot fall, learns nothing with it (return -1) and keeps the default.
log_std() { case "$1" in energylim-hopper|energylim-walker2d|energylim-ant) echo -1.6 ;; *) echo -0.5 ;; esac; }
for task in "${tasks[@]}"; do
  run=runs/expert-$task-s0
  dest=data/experts/$task
  mkdir -p "$run" "$dest"
  "$darl" expert --task "$task" --rounds "$(rounds "$task")" --seed 0 --init-log-std "$(log_std "$task")" --out "$run" > "$run/summary.json"
  cp "$run/policy.bin" "$run/learning_curve.png" "$run/metrics.jsonl" "$dest/"
  "$darl" demos --task "$task" --episodes "$(episodes "$task")" --seed 0 --out "$dest/demos.bin" | tail -n 1 > "$dest/demos.json"
  "$darl" eval-policy --task "$task" --policy "$dest/policy.bin" --episodes 5 --seed 1 | tail -n 1 > "$dest/eval.json"
  echo "$task: $(cat "$dest/eval.json" | head -c 200)"
done
