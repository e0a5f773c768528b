#!/usr/bin/env python3
"""Prints the reward-server table of docs/rewards.md from results/bench/reward.jsonl."""
import json, sys
path = sys.argv[1] if len(sys.argv) > 1 else "results/bench/reward.jsonl"
rows = [json.loads(l) for l in open(path) if l.strip()]
print("| members m | pairs n | clients k | p50 ms | p99 ms | pairs/s | GFLOP/s | GEMM GFLOP/s | fraction |")
print("|---|---|---|---|---|---|---|---|---|")
for d in sorted(rows, key=lambda d: (d["members"], d["pairs"], d["clients"])):
    print(f"| {d['members']} | {d['pairs']} | {d['clients']} | {d['p50_ms']:.1f} | {d['p99_ms']:.1f} "
          f"| {d['pairs_per_sec']:,.0f} | {d['gflops']:.0f} | {d['gemm_gflops']:.0f} | {d['gemm_fraction']:.2f} |")
