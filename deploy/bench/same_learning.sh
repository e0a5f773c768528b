#!/usr/bin/env bash
# Whether two builds learn the same rewards: tiny `darl learn` runs of six methods
# (seed 1, 3 iterations) with each binary, then their metrics (timings removed) and
# `darl ensemble members` reports (anchors, rewards on the shipped demos) compared.
# For refactors that must leave results bit-identical.
# Usage: deploy/bench/same_learning.sh <darl-before> <darl-after>
set -euo pipefail
work=$(mktemp -d /tmp/same-learning.XXXX)
trap 'rm -rf "$work"' EXIT
algos="darl gail-dac airl-so gail-b vail gail-e"
for side in a b; do
  bin=$1; [ "$side" = b ] && bin=$2
  # The same path for both binaries: the provenance names the command.
  cp "$bin" "$work/darl"
  for a in $algos; do
    "$work/darl" learn --task hopper --algo "$a" --scale tiny --iterations 3 --seed 1 \
      --out "$work/run/$a" --quiet > /dev/null 2> "$work/$side-$a.err"
    python3 -c '
import json, sys
for line in open(sys.argv[1]):
    d = json.loads(line)
    print(json.dumps({k: v for k, v in d.items() if "seconds" not in k}, sort_keys=True))
' "$work/run/$a/metrics.jsonl" > "$work/$side-$a.metrics"
    "$work/darl" ensemble members "$work/run/$a/reward.ensemble" --out "$work/members" 2>/dev/null \
      | tail -1 | python3 -c 'import json, sys; d = json.load(sys.stdin); d.pop("ensemble", None); d.pop("out", None); print(json.dumps(d, sort_keys=True))' \
      > "$work/$side-$a.members"
    [ -s "$work/$side-$a.metrics" ] && [ -s "$work/$side-$a.members" ] \
      || { echo "$a: $bin left no metrics or ensemble (see $work/$side-$a.err)" >&2; exit 2; }
    rm -rf "$work/run/$a"
  done
done
status=0
for a in $algos; do
  if cmp -s "$work/a-$a.metrics" "$work/b-$a.metrics" && cmp -s "$work/a-$a.members" "$work/b-$a.members"; then
    echo "$a: same"
  else
    echo "$a: DIFFERENT"; status=1
  fi
done
exit $status
