#!/usr/bin/env python3
"""Summarizes results/cross-engine/runs/<task>-<reward>-s<seed>.json (deploy/cross_engine/train.py)
into summary.json, summary.md and learning_curves.png: per task and reward, the final true
MuJoCo return and RC over seeds (mean ± standard error), and the mean true-return curve.
Usage: python report.py [results/cross-engine]"""
import glob
import json
import os
import sys

import numpy as np

root = sys.argv[1] if len(sys.argv) > 1 else "results/cross-engine"
runs = [json.load(open(p)) for p in sorted(glob.glob(f"{root}/runs/*.json"))]
if not runs:
    raise SystemExit(f"no runs in {root}/runs")


def name(r):
    return "oracle" if r["reward"] == "true" else r["reward"].split("/")[-2].split("-i")[0]


def mse(xs):
    xs = [x for x in xs if x is not None]
    if not xs:
        return None, None
    return float(np.mean(xs)), (float(np.std(xs, ddof=1) / np.sqrt(len(xs))) if len(xs) > 1 else None)


groups = {}
for r in runs:
    groups.setdefault((r["task"], name(r)), []).append(r)
summary = {}
for (task, method), rs in sorted(groups.items()):
    fr, fr_se = mse([r["final_return"] for r in rs])
    rc, rc_se = mse([r["rc"] for r in rs])
    summary.setdefault(task, {})[method] = {
        "seeds": sorted(r["seed"] for r in rs), "final_return": fr, "final_return_se": fr_se,
        "rc": rc, "rc_se": rc_se, "rc_seeds": sum(r["rc"] is not None for r in rs),
        "env_steps": rs[0]["env_steps"]}
json.dump(summary, open(f"{root}/summary.json", "w"), indent=1)
pm = lambda v, se, d: "–" if v is None else (f"{v:.{d}f}" + (f" ± {se:.{d}f}" if se is not None else ""))
lines = ["| task | reward | seeds | final true MuJoCo return | RC (seeds with one) |", "|---|---|---|---|---|"]
for task, ms in summary.items():
    for m, v in ms.items():
        lines.append(f"| {task} | {m} | {len(v['seeds'])} | {pm(v['final_return'], v['final_return_se'], 0)} | "
                     f"{pm(v['rc'], v['rc_se'], 2)} ({v['rc_seeds']}) |")
open(f"{root}/summary.md", "w").write("\n".join(lines) + "\n")
print("\n".join(lines))

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

tasks = sorted(summary)
fig, axes = plt.subplots(1, len(tasks), figsize=(6 * len(tasks), 4), squeeze=False)
for ax, task in zip(axes[0], tasks):
    for (t, m), rs in sorted(groups.items()):
        if t != task:
            continue
        xs = np.linspace(0, rs[0]["env_steps"], 50)
        ys = []
        for r in rs:
            ep = r["episodes"]
            if len(ep) < 2:
                continue
            t_ep = np.array([e["t"] for e in ep], float)
            ret = np.array([e["true_return"] for e in ep])
            # A running mean over the last (up to) 20 episodes, read at 50 points.
            c = np.concatenate([[0.0], np.cumsum(ret)])
            k = np.arange(1, len(ret) + 1)
            w = np.minimum(k, 20)
            sm = (c[k] - c[k - w]) / w
            ys.append(np.interp(xs, t_ep, sm))
        if ys:
            ax.plot(xs, np.mean(ys, axis=0), label=f"{m} ({len(ys)} seeds)")
    ax.set_title(f"{task}: SB3 PPO in MuJoCo on rewards learned on rapier")
    ax.set_xlabel("env steps")
    ax.set_ylabel("true MuJoCo return (training episodes)")
    ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(os.path.join(root, "learning_curves.png"), dpi=80)
