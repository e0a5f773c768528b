#!/usr/bin/env python3
"""GAIL's learner on Hopper, seed 0, under the paper's protocol and with one knob
changed each (results/diagnosis/learners/commands.sh and dm1.sh): per iteration, the
learner's stochastic training return and the discriminator's mean D on expert rows and
on the learner's batch. From the runs' metrics.jsonl (runs/ is not committed), writes
results/diagnosis/learners/curves.json (the curves themselves), table.md, and
curves.png where matplotlib is importable (e.g. the cross-engine venv's python).
Usage: python3 deploy/bench/diagnosis_learners.py"""
import json
import os

OUT = "results/diagnosis/learners"
RUNS = [
    ("the paper's (5 minibatches, lr 5e-4, σ0 0.61)", "gail-s0", "runs/compare/hopper-learn/gail-i100-s0"),
    ("initial σ 0.2 (--init-log-std -1.6)", "gail-ls-1.6-s0", "runs/diagnosis/learners/gail-ls-1.6-s0"),
    ("1 gradient step per update (--disc-minibatches 1)", "gail-dm1-s0", "runs/diagnosis/learners/gail-dm1-s0"),
    ("lr 5e-5 (--disc-lr 5e-5)", "gail-lr5e-5-s0", "runs/diagnosis/learners/gail-lr5e-5-s0"),
    ("1 step per update + 50 PPO minibatches", "gail-dm1-ppo50-s0", "runs/diagnosis/learners/gail-dm1-ppo50-s0"),
]
MARKS = [10, 25, 50, 75, 100]


def curve(run):
    rows = [json.loads(l) for l in open(os.path.join(run, "metrics.jsonl"))]
    out = []
    for r in rows:
        d = r.get("reward") or {}
        out.append(
            {
                "iteration": r["iteration"],
                "train_return": r.get("train_return"),
                "d_expert": d.get("d_expert"),
                "d_learner": d.get("d_learner"),
            }
        )
    return out


def learned(name):
    """The learning run's summary (its final policy's deterministic evaluation)."""
    path = os.path.join(OUT, f"learn-{name}.json")
    return json.load(open(path)) if os.path.exists(path) else None


def main():
    curves = {}
    for label, name, run in RUNS:
        if os.path.exists(os.path.join(run, "metrics.jsonl")):
            curves[name] = {"label": label, "run": run, "iterations": curve(run)}
        elif os.path.exists(os.path.join(OUT, "curves.json")):
            old = json.load(open(os.path.join(OUT, "curves.json"))).get(name)
            if old:
                curves[name] = old
    with open(os.path.join(OUT, "curves.json"), "w") as f:
        json.dump(curves, f, indent=1)
    lines = [
        "| GAIL, Hopper, seed 0 | stochastic training return at iterations "
        + " / ".join(map(str, MARKS))
        + " | final policy, deterministic (5 episodes) | D expert / learner, last iteration |",
        "|---|---|---|---|",
    ]
    for label, name, _ in RUNS:
        c = curves.get(name)
        if not c:
            continue
        by = {x["iteration"]: x for x in c["iterations"]}
        rets = " / ".join(
            f"{by[i]['train_return']:.0f}" if i in by and by[i]["train_return"] is not None else "–"
            for i in MARKS
        )
        s = learned(name)
        ev = f"{s['eval_true_return']:,.0f}" if s and s.get("eval_true_return") is not None else "–"
        last = c["iterations"][-1]
        d = (
            f"{last['d_expert']:.2f} / {last['d_learner']:.3f}"
            if last.get("d_expert") is not None
            else "–"
        )
        done = "" if last["iteration"] >= 100 else f" (to iteration {last['iteration']})"
        lines.append(f"| {label}{done} | {rets} | {ev} | {d} |")
    with open(os.path.join(OUT, "table.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("no matplotlib: curves.png not written")
        return
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5))
    for name, c in curves.items():
        it = [x["iteration"] for x in c["iterations"] if x["train_return"] is not None]
        ret = [x["train_return"] for x in c["iterations"] if x["train_return"] is not None]
        (line,) = a.plot(it, ret, label=c["label"])
        it = [x["iteration"] for x in c["iterations"] if x["d_expert"] is not None]
        b.plot(it, [x["d_expert"] for x in c["iterations"] if x["d_expert"] is not None], color=line.get_color())
        b.plot(
            it,
            [x["d_learner"] for x in c["iterations"] if x["d_learner"] is not None],
            color=line.get_color(),
            linestyle="--",
        )
    a.axhline(3247, color="grey", linewidth=0.8)
    a.text(1, 3247, "our expert", va="bottom", color="grey")
    a.set(xlabel="iteration (10,000 env steps each)", ylabel="stochastic training return", title="GAIL's learner, Hopper, seed 0")
    a.legend(fontsize=8)
    b.set(xlabel="iteration", ylabel="mean D", title="D on expert rows (solid) and the learner's batch (dashed)", ylim=(0, 1))
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "curves.png"), dpi=110)
    print(f"wrote {OUT}/curves.png")


if __name__ == "__main__":
    main()
