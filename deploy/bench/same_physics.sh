#!/usr/bin/env bash
# Whether two builds simulate the same robots bit for bit: expert episodes (`darl demos`,
# 2 episodes, seed 3), random-action rollouts in a perturbed env (gravity x1.7) and a
# traced sweep of perturbed gravity and damping with random and expert actions, of the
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
    # A sweep of perturbed dynamics, random and expert actions, every step traced: 16
    # rollouts per robot (2 seeds x gravity 0.6, 1.4 x damping 0.5, 2 x 2 policies).
    for s in 2 7; do for g in 0.6 1.4; do for d in 0.5 2.0; do
      for pol in random "$root/data/experts/$t/policy.bin"; do
        "$work/darl" rollout --task "$t" --policy "$pol" --episodes 3 --seed "$s" \
          --gravity-scale "$g" --damping-scale "$d" --trace "$work/trace.csv" > /dev/null
        cat "$work/trace.csv" >> "$work/$side/sweep-$t.csv"
      done
    done; done; done
  done
done
status=0
for t in $tasks; do
  if cmp -s "$work/a/demo-$t.bin" "$work/b/demo-$t.bin" && cmp -s "$work/a/random-$t.json" "$work/b/random-$t.json" \
    && cmp -s "$work/a/sweep-$t.csv" "$work/b/sweep-$t.csv"; then
    echo "$t: same"
  else
    echo "$t: DIFFERENT"; status=1
  fi
done
exit $status
