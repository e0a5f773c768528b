#!/usr/bin/env bash
# Reruns of the reward-server targets that single table cells decide on a noisy machine:
# the m = 100 -> 1000 latency ratio at n = 10,000 (the two cells interleaved, two
# rounds), the n = 10,000, m = 100, k = 4 cell (two rounds) and the n = 128, m = 100,
# k = 1 latency cell (five rounds). One JSON summary per run.
# Usage: deploy/bench/reward_checks.sh > results/bench/reward_checks.jsonl
set -euo pipefail
darl=${DARL:-target/release/darl}
for _ in 1 2; do
  for m in 100 1000; do "$darl" bench reward --members "$m" --pairs 10000 --clients 1 --requests 3 | tail -1; done
done
for _ in 1 2; do "$darl" bench reward --members 100 --pairs 10000 --clients 4 --requests 3 | tail -1; done
for _ in 1 2 3 4 5; do "$darl" bench reward --members 100 --pairs 128 --clients 1 --requests 40 | tail -1; done
