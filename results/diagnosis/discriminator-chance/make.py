#!/usr/bin/env python3
"""DARL's discriminator at chance: per-iteration reward-learning statistics of the
campaign's DARL and GAIL-E rewards, and where the GAIL loss reaches 2 ln 2.

From the repository root:

    python3 results/diagnosis/discriminator-chance/make.py            # stats/ and summary.json
    python3 results/diagnosis/discriminator-chance/make.py --plot     # and bce.png, eta.png (matplotlib)
    sh results/diagnosis/discriminator-chance/eta.sh runs/bin/darl    # first: the three η runs (~6 min)

Reads `runs/compare/<task>-learn/<run>/metrics.jsonl` and `learn.json` (written by
`darl campaign run`; lost with `runs/`, hence the copy) and writes, per run,
`stats/<task>-<run>.jsonl` (one line per iteration of Algorithm 2: the GAIL loss `bce`,
Eq. 2 with each class averaged over its rows, so 2 ln 2 = 1.386 at chance; the vCLUB
estimate `mi`; the accuracies and mean D on both classes; the transition net's MSE),
then `summary.json` from those copies, and prints the summary as a Markdown table.
Without `runs/` it rebuilds summary.json and the picture from the committed stats/.
"""
import glob
import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
TASKS = ["hopper", "halfcheetah", "walker2d", "ant"]
KEYS = ["iteration", "bce", "mi", "acc_expert", "acc_learner", "d_expert", "d_learner",
        "transition_mse"]
CHANCE = 2 * math.log(2)
# An iteration "at chance": the GAIL loss within 0.09 of 2 ln 2 (1.3 and above).
AT_CHANCE = 1.3


def read_run(d):
    """The rounds of `metrics.jsonl` and the head of `learn.json` of run folder `d`, or
    None (the reason printed) where either cannot be read."""
    try:
        with open(os.path.join(d, "metrics.jsonl")) as f:
            rows = [json.loads(line) for line in f if line.strip()]
        with open(os.path.join(d, "learn.json")) as f:
            learn = json.load(f)
    except (OSError, ValueError) as e:
        print(f"skipping {d}: {e}", file=sys.stderr)
        return None
    head = {k: learn.get(k) for k in ("task", "algo", "commit", "reward_digest",
                                      "eval_true_return", "iterations", "members")}
    return rows, head


def write_jsonl(out, head, lines):
    """`{"learn": head}`, then one line per item of `lines`."""
    with open(out, "w") as f:
        f.write(json.dumps({"learn": head}) + "\n")
        for line in lines:
            f.write(json.dumps(line) + "\n")


def copy_stats():
    """Copies the reward statistics of every DARL and GAIL-E learning run in runs/."""
    os.makedirs(os.path.join(HERE, "stats"), exist_ok=True)
    n = 0
    for task in TASKS:
        pattern = os.path.join(ROOT, "runs", "compare", f"{task}-learn", "*")
        for d in sorted(glob.glob(pattern)):
            run = os.path.basename(d)
            if not (run.startswith("darl-") or run.startswith("gail-e-")):
                continue
            got = read_run(d)
            if got is None:
                continue
            rows, head = got
            stats = [{k: r["reward"][k] for k in KEYS} for r in rows if r.get("reward")]
            write_jsonl(os.path.join(HERE, "stats", f"{task}-{run}.jsonl"), head, stats)
            n += 1
    return n


def copy_eta_runs():
    """Copies the HalfCheetah seed-0 runs of 20 iterations at several η (runs/diag-chance/,
    made by eta.sh): reward statistics per iteration and the learner's return per round."""
    os.makedirs(os.path.join(HERE, "eta"), exist_ok=True)
    n = 0
    for d in sorted(glob.glob(os.path.join(ROOT, "runs", "diag-chance", "eta*-s0"))):
        got = read_run(d)
        if got is None:
            continue
        rows, head = got
        lines = []
        for r in rows:
            line = {"round": r["iteration"], "train_return": r.get("train_return")}
            if r.get("reward"):
                line["reward"] = {k: r["reward"][k] for k in KEYS}
            lines.append(line)
        write_jsonl(os.path.join(HERE, "eta", os.path.basename(d) + ".jsonl"), head, lines)
        n += 1
    return n


def load_eta():
    runs = []
    for p in sorted(glob.glob(os.path.join(HERE, "eta", "*.jsonl"))):
        with open(p) as f:
            lines = [json.loads(line) for line in f if line.strip()]
        eta = os.path.basename(p)[len("eta"):-len("-s0.jsonl")]
        runs.append({"eta": eta, "learn": lines[0]["learn"], "rounds": lines[1:]})
    return runs


def plot_eta(runs, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (top, bottom) = plt.subplots(1, 2, figsize=(12, 4.2))
    for i, run in enumerate(runs):
        label = f"η = {run['eta']} (eval {run['learn']['eval_true_return']:.0f})"
        it = [r["reward"] for r in run["rounds"] if "reward" in r]
        top.plot([s["iteration"] for s in it], [s["bce"] for s in it], color=f"C{i}", label=label)
        tr = [(r["round"], r["train_return"]) for r in run["rounds"] if r["train_return"] is not None]
        bottom.plot([t[0] for t in tr], [t[1] for t in tr], color=f"C{i}", label=label)
    top.axhline(CHANCE, color="k", lw=0.8, ls=":")
    top.set_xlabel("iteration of Algorithm 2")
    top.set_ylabel("GAIL loss (2 ln 2 dotted: chance)")
    top.legend(fontsize=8)
    bottom.set_xlabel("PPO round (5 per iteration)")
    bottom.set_ylabel("learning policy's true return (training episodes)")
    bottom.legend(fontsize=8)
    fig.suptitle(f"HalfCheetah, DARL seed 0, its first 20 iterations at {len(runs)} values of η")
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def load():
    runs = []
    for p in sorted(glob.glob(os.path.join(HERE, "stats", "*.jsonl"))):
        with open(p) as f:
            lines = [json.loads(line) for line in f if line.strip()]
        runs.append({"name": os.path.basename(p)[:-len(".jsonl")], "learn": lines[0]["learn"],
                     "stats": lines[1:]})
    return runs


def summarize(run):
    s = run["stats"]
    bce = [r["bce"] for r in s]
    at = [r["iteration"] for r in s if r["bce"] >= AT_CHANCE]
    tm = [r["transition_mse"] for r in s if r["transition_mse"] is not None
          and not (isinstance(r["transition_mse"], float) and math.isnan(r["transition_mse"]))]
    last = s[-10:]
    return {
        "run": run["name"],
        "task": run["learn"]["task"],
        "algo": run["learn"]["algo"],
        "commit": run["learn"]["commit"],
        "reward_digest": run["learn"]["reward_digest"],
        "iterations": len(s),
        "bce_first": bce[0] if bce else None,
        "bce_last10": sum(r["bce"] for r in last) / len(last) if last else None,
        "first_at_chance": at[0] if at else None,
        "iterations_at_chance": len(at),
        "gap_last10": sum(r["d_expert"] - r["d_learner"] for r in last) / len(last) if last else None,
        "transition_mse_first": tm[0] if tm else None,
        "transition_mse_last": tm[-1] if tm else None,
        "eval_true_return": run["learn"]["eval_true_return"],
    }


def table(rows):
    f = lambda v, d=2: "–" if v is None else f"{v:.{d}f}"
    out = ["| task | run | eval return of the learning policy | GAIL loss, iteration 1 → last 10 | first iteration at chance | iterations at chance | D_expert − D_learner, last 10 | transition MSE, first → last |",
           "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['task']} | {r['run'].split('-', 1)[1]} | {r['eval_true_return']:.0f} | "
                   f"{f(r['bce_first'])} → {f(r['bce_last10'])} | "
                   f"{r['first_at_chance'] if r['first_at_chance'] is not None else '–'} | "
                   f"{r['iterations_at_chance']} | {f(r['gap_last10'], 3)} | "
                   f"{f(r['transition_mse_first'])} → {f(r['transition_mse_last'])} |")
    return "\n".join(out)


def paper_eta_departure(run):
    """Whether a DARL run of a robot whose campaign η departs from the paper's (its run
    names carry `-eta`: HalfCheetah, Ant) was learned at the paper's η instead (no `-eta`
    in its name: `darl compare --eta 0.02`, results/transfer/table1-eta0.02)."""
    return run["learn"]["task"] in ("halfcheetah", "ant") and "-eta" not in run["name"]


def plot(runs, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 4, figsize=(16, 7), sharex=True)
    for j, task in enumerate(TASKS):
        top, bottom = axes[0][j], axes[1][j]
        for run in (r for r in runs if r["learn"]["task"] == task):
            it = [s["iteration"] for s in run["stats"]]
            darl = run["learn"]["algo"] == "darl"
            seed = run["name"].rsplit("-s", 1)[1]
            paper_eta = darl and paper_eta_departure(run)
            style = dict(color=f"C{seed}", ls="-." if paper_eta else "-" if darl else "--",
                         lw=1.2)
            name = "DARL, paper's η" if paper_eta else "DARL" if darl else "GAIL-E"
            label = f"{name} seed {seed} ({run['learn']['eval_true_return']:.0f})"
            top.plot(it, [s["bce"] for s in run["stats"]], label=label, **style)
            if darl:
                bottom.plot(it, [s["transition_mse"] for s in run["stats"]], label=label, **style)
        top.axhline(CHANCE, color="k", lw=0.8, ls=":")
        top.set_title(task)
        top.set_ylim(0, 1.6)
        top.legend(fontsize=7, loc="lower right")
        bottom.set_xlabel("iteration of Algorithm 2")
    axes[0][0].set_ylabel("GAIL loss (2 ln 2 dotted: chance)")
    axes[1][0].set_ylabel("DARL transition net's MSE")
    fig.suptitle("Reward learning: the discriminator's loss per iteration "
                 "(in brackets: the learning policy's return)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def fmt(v):
    return "-" if v is None else f"{v:.2f}"


def main():
    if os.path.isdir(os.path.join(ROOT, "runs", "compare")):
        print(f"copied the statistics of {copy_stats()} runs", file=sys.stderr)
    if os.path.isdir(os.path.join(ROOT, "runs", "diag-chance")):
        print(f"copied {copy_eta_runs()} runs at other η", file=sys.stderr)
    runs = load()
    if not runs:
        sys.exit("no stats/: run from a checkout whose runs/compare/ holds the campaign's rewards")
    rows = [summarize(r) for r in runs]
    with open(os.path.join(HERE, "summary.json"), "w") as f:
        json.dump({"at_chance": AT_CHANCE, "chance": CHANCE, "runs": rows}, f, indent=1)
    print(table(rows))
    eta = load_eta()
    for run in eta:
        it = [r["reward"] for r in run["rounds"] if "reward" in r]
        at = [s["iteration"] for s in it if s["bce"] >= AT_CHANCE]
        print(f"eta {run['eta']}: eval {run['learn']['eval_true_return']:.0f}, GAIL loss "
              f"{it[0]['bce']:.2f} -> {it[-1]['bce']:.2f}, first at chance "
              f"{at[0] if at else '-'}, at chance {len(at)} of {len(it)}, transition MSE "
              f"{fmt(it[0]['transition_mse'])} -> {fmt(it[-1]['transition_mse'])} (none at η = 0)")
    if "--plot" in sys.argv:
        plot(runs, os.path.join(HERE, "bce.png"))
        if eta:
            plot_eta(eta, os.path.join(HERE, "eta.png"))


if __name__ == "__main__":
    main()
