"""The sim table of docs/benchmarks.md from results/bench/sim.jsonl (deploy/bench/compare_sim.sh):
per task, the median steps/s of each engine over the rounds and the range of the
per-round ratios darl / Gymnasium (and darl / baseline when there is one)."""
import collections
import json
import statistics
import sys

TARGET = {"hopper": "3x", "walker2d": "3x", "halfcheetah": "3x", "ant": "1.5x", "humanoid": "1x"}
rows = collections.defaultdict(dict)
commits = {}
for line in open(sys.argv[1] if len(sys.argv) > 1 else "results/bench/sim.jsonl"):
    d = json.loads(line)
    r = d["result"]
    rows[(r["task"], d["round"])][d["engine"]] = r["steps_per_sec"]
    if "commit" in d:
        commits[d["engine"]] = d["commit"]
base = "darl-baseline" in commits
head = "| task | DARL-rs steps/s (20 envs, 1 thread) | Gymnasium v4 steps/s (1 env) | ratio | target |"
sep = "|---|---|---|---|---|"
if base:
    head += f" baseline {commits['darl-baseline']} steps/s | ours / baseline |"
    sep += "---|---|"
print(f"darl {commits.get('darl', '?')}" + (f", baseline {commits['darl-baseline']}" if base else ""))
print(head)
print(sep)
for task in TARGET:
    rs = [v for (t, _), v in sorted(rows.items()) if t == task]
    if not rs:
        continue
    med = lambda k: statistics.median(v[k] for v in rs)
    ratio = sorted(v["darl"] / v["gymnasium"] for v in rs)
    line = (f"| {task} | {med('darl'):,.0f} | {med('gymnasium'):,.0f} | "
            f"{ratio[0]:.1f}-{ratio[-1]:.1f}x | {TARGET[task]} |")
    if base:
        b = sorted(v["darl"] / v["darl-baseline"] for v in rs)
        line += f" {med('darl-baseline'):,.0f} | {b[0]:.2f}-{b[-1]:.2f}x |"
    print(line)
