#!/usr/bin/env bash
# GAIL's learner on Hopper, seed 0, the paper's protocol but for one knob each (darl
# learn): does it imitate faster with a smaller initial policy σ (its exploration
# noise sets it apart from the expert's deterministic actions), with one gradient step
# per discriminator update instead of 5 minibatches, or with a 10× smaller
# discriminator learning rate? The baseline is the campaign's own reward,
# runs/compare/hopper-learn/gail-i100-s0 (results/transfer/hopper-gravity/learn/gail-s0.json).
# Each variant's summary goes to learn-gail-<name>-s0.json here; one that exists is
# skipped. Usage: results/diagnosis/learners/commands.sh [path/to/darl]
set -euo pipefail
DARL=${1:-runs/bin/darl}
OUT=results/diagnosis/learners
for v in ls-1.6:--init-log-std=-1.6 dm1:--disc-minibatches=1 lr5e-5:--disc-lr=5e-5; do
  name=${v%%:*} flag=${v#*:}
  json=$OUT/learn-gail-$name-s0.json
  [ -f "$json" ] && continue
  nice -n 10 "$DARL" learn --task hopper --algo gail --seed 0 "$flag" \
    --out runs/diagnosis/learners/gail-$name-s0 --quiet > "$json.tmp"
  tail -n 1 "$json.tmp" > "$json" && rm "$json.tmp"
done
