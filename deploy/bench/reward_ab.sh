#!/usr/bin/env bash
# Two builds of `darl` side by side on the reward server's target cells, interleaved
# (the machine is shared and its speed drifts: compare within a round, not across).
# Usage: deploy/bench/reward_ab.sh OLD_DARL NEW_DARL [rounds] >> results/bench/reward_ab.txt
# Columns: build, cell, p50 ms, GFLOP/s, GEMM GFLOP/s (same bench), fraction.
set -euo pipefail
old=$1 new=$2 rounds=${3:-2}
echo "# $(date -u +'%F %H:%M UTC'): $old vs $new, $rounds interleaved rounds"
for _ in $(seq "$rounds"); do
  for cell in "100 10000 3" "100 128 40"; do
    set -- $cell
    for b in "$old" "$new"; do
      "$b" bench reward --members "$1" --pairs "$2" --clients 1 --requests "$3" | tail -1 |
        python3 -c "import json,sys; d=json.loads(sys.stdin.read()); print('$b', 'm=%d n=%d' % (d['members'], d['pairs']), round(d['p50_ms'], 1), round(d['gflops']), round(d['gemm_gflops']), round(d['gemm_fraction'], 3))"
    done
  done
done
