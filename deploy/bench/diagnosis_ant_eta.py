#!/usr/bin/env python3
"""Ant's DARL with three MI weights: the default (the paper's eta = 0.1), eta = 0.005
(the paper's eta x its transition loss over ours, the rule learner/src/eta.rs applies
where our loss is measured) and eta = 0; the first 20 iterations (1M env steps) of
each. From the runs' metrics.jsonl, writes results/diagnosis/ant-eta/summary.json and
table.md, and curves.png where matplotlib is importable.
Usage: python3 deploy/bench/diagnosis_ant_eta.py   (after deploy/bench/diagnosis_ant_eta.sh)"""
import json
import os
import statistics

OUT = "results/diagnosis/ant-eta"
RUNS = [
    ("0.1 (default, the paper's)", "runs/compare/ant-learn/darl-i100-s0"),
    ("0.05", "runs/diagnosis/ant-eta/eta0.05-s0"),
    ("0.02", "runs/diagnosis/ant-eta/eta0.02-s0"),
    ("0.005 (paper eta x loss / ours)", "runs/diagnosis/ant-eta/eta0.005-s0"),
    ("0 (no MI term)", "runs/diagnosis/ant-eta/eta0-s0"),
]
ITERATIONS = 20


def load(run):
    rows = [json.loads(l) for l in open(os.path.join(run, "metrics.jsonl"))]
    rounds = [r for r in rows if r.get("train_return") is not None]
    iters = [r["reward"] for r in rows if r.get("reward")][:ITERATIONS]
    return rounds[: 5 * ITERATIONS], iters


def mean(xs):
    """The mean of the values that are there (None when none is: eta = 0 trains no
    transition net and writes no MI estimate)."""
    xs = [x for x in xs if x is not None]
    return statistics.mean(xs) if xs else None


def fmt(x):
    return "–" if x is None else f"{x:.2f}"


def summary(label, run):
    rounds, iters = load(run)
    tail = [r["train_return"] for r in rounds[-25:]]
    gap = [i["d_expert"] - i["d_learner"] for i in iters]
    learn = json.load(open(os.path.join(run, "learn.json")))
    return {
        "eta": label,
        "run": run,
        "eval_true_return": learn["eval_true_return"],
        "learn_iterations": learn["iterations"],
        "iterations": len(iters),
        "rounds": len(rounds),
        "train_return_last_25_rounds": statistics.mean(tail),
        "train_length_last_25_rounds": statistics.mean(r["train_length"] for r in rounds[-25:]),
        "d_expert_minus_d_learner_first_5": statistics.mean(gap[:5]),
        "d_expert_minus_d_learner_last_10": statistics.mean(gap[-10:]),
        # Without a transition net (eta = 0) the MI estimate is written as 0: not one.
        "mi_last_10": mean(i.get("mi") for i in iters[-10:] if i.get("transition_mse") is not None),
        "transition_mse_mean": mean(i.get("transition_mse") for i in iters),
        "curve": [r["train_return"] for r in rounds],
        "gap": gap,
    }


def main():
    os.makedirs(OUT, exist_ok=True)
    rows = [summary(l, r) for l, r in RUNS if os.path.exists(os.path.join(r, "learn.json"))]
    with open(os.path.join(OUT, "summary.json"), "w") as f:
        json.dump(rows, f, indent=1)
    lines = [
        "| eta | learner's policy, rounds 76-100: true return | episode length | D(expert) − D(learner), iterations 1-5 | the same, iterations 11-20 | vCLUB MI estimate, iterations 11-20 | transition loss (mean) | saved policy's eval return (its run's length) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['eta']} | {r['train_return_last_25_rounds']:.0f} | {r['train_length_last_25_rounds']:.0f} | "
            f"{r['d_expert_minus_d_learner_first_5']:.2f} | {r['d_expert_minus_d_learner_last_10']:.2f} | "
            f"{fmt(r['mi_last_10'])} | {fmt(r['transition_mse_mean'])} | "
            f"{r['eval_true_return']:.0f} ({r['learn_iterations']} iterations) |"
        )
    t = "runs/diagnosis/ant-eta/transfer-eta0.005-s0/transfer.json"
    if os.path.exists(t):
        tr = json.load(open(t))
        transfer = {k: tr.get(k) for k in ("rc", "final_return", "rounds", "members")}
        with open(os.path.join(OUT, "summary.json"), "w") as f:
            json.dump({"runs": rows, "transfer_eta0.005": transfer}, f, indent=1)
        lines += ["", f"eta 0.005's reward (20 members) in the gravity transfer task, B = {transfer['rounds']}: "
                  f"RC {transfer['rc']:.2f}, final true return {transfer['final_return']:.0f}."]
    table = "\n".join(lines) + "\n"
    open(os.path.join(OUT, "table.md"), "w").write(table)
    print(table)
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("(no matplotlib: curves.png not drawn)")
        return
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for r in rows:
        ax[0].plot(range(1, len(r["curve"]) + 1), r["curve"], label=f"eta {r['eta']}")
        ax[1].plot(range(1, len(r["gap"]) + 1), r["gap"], label=f"eta {r['eta']}")
    ax[0].set(xlabel="round (10,000 env steps)", ylabel="true return of the learner's policy", title="Ant, DARL reward learning, seed 0")
    ax[1].set(xlabel="iteration of Algorithm 2", ylabel="D(expert) - D(learner)", title="how well D tells expert from learner")
    ax[0].legend()
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "curves.png"), dpi=110)


main()
