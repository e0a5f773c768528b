#!/usr/bin/env bash
# Whether two builds simulate the same robots bit for bit: expert episodes (`darl demos`,
# 2 episodes, seed 3) and random-action rollouts in a perturbed env (gravity x1.7) of the
# five robots with each binary (TASKS overrides the list), the demo files and rollout summaries compared byte for
# byte. For changes to the physics code (vendor/rapier*) that must not change a result.
# Usage: deploy/bench/same_physics.sh <darl-before> <darl-after>
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d /tmp/same-physics.XXXX)
trap 'rm -rf "$work"' EXIT
tasks=${TASKS:-"hopper walker2d halfcheetah ant humanoid"}
for side in a b; do
  bin=$1; [ "$side" = b ] && bin=$2
  mkdir -p "$work/$side"
  # The same path for both binaries: demo files record the command that made them.
  cp "$bin" "$work/darl"
  for t in $tasks; do
    (cd "$work" && ./darl demos --task "$t" --episodes 2 --seed 3 \
      --policy "$root/data/experts/$t/policy.bin" --out "demo-$t.bin" > /dev/null 2> "$side/$t.err") \
      || { echo "$t: $bin failed (see $work/$side/$t.err)" >&2; exit 2; }
    mv "$work/demo-$t.bin" "$work/$side/demo-$t.bin"
    "$work/darl" rollout --task "$t" --policy random --episodes 5 --seed 1 --gravity-scale 1.7 \
      | tail -1 > "$work/$side/random-$t.json"
  done
done
status=0
for t in $tasks; do
  if cmp -s "$work/a/demo-$t.bin" "$work/b/demo-$t.bin" && cmp -s "$work/a/random-$t.json" "$work/b/random-$t.json"; then
    echo "$t: same"
  else
    echo "$t: DIFFERENT"; status=1
  fi
done
exit $status
