#!/usr/bin/env bash
# Is PPO's update count why the paper's learners imitate faster than ours?
# (results/diagnosis/ppo-updates/README.md). PPO on Hopper's true reward in the original
# robot, 100 rounds of 10,000 samples (1M env steps, an AIL learning run's budget),
# seed 0, through the bus (`darl run`): the paper's 10 epochs × 5 minibatches (50
# gradient steps a round), then 50 minibatches (500) and 156 (1,560: SB3's minibatch of
# 64). Each run's deterministic return at the end (`darl eval-policy`, 5 episodes)
# and its metrics go into <name>.json here.
set -euo pipefail
D=${1:-runs/bin/darl}
W=runs/diagnosis/ppo-updates
R=results/diagnosis/ppo-updates
mkdir -p $W $R
for mb in 5 50 156; do
  name=hopper-mb$mb-s0
  [ -f $R/$name.json ] && continue
  cat > $W/$name.toml <<TOML
task = "hopper"
actors = 2
envs_per_actor = 10
steps = 500
rounds = 100
seed = 0
record = false
ppo_minibatches = $mb
TOML
  [ -f $W/$name/policy.bin ] && [ "$(wc -l < $W/$name/metrics.jsonl)" -ge 100 ] || \
    "$D" run $W/$name.toml --out $W/$name --quiet > /dev/null
  eval=$("$D" eval-policy --task hopper --policy $W/$name/policy.bin --episodes 5 | tail -1)
  python3 - "$W/$name/metrics.jsonl" "$eval" "$mb" > $R/$name.json <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
at = {r["iteration"]: r for r in rows}
print(json.dumps({
    "minibatches": int(sys.argv[3]), "epochs": 10, "rounds": len(rows),
    "train_return": {k: at[k]["train_return"] for k in (10, 25, 50, 75, 100) if k in at},
    "ppo_seconds_mean": sum(r.get("ppo_seconds") or r["update_seconds"] for r in rows) / len(rows),
    "eval": json.loads(sys.argv[2]),
}))
PY
done
