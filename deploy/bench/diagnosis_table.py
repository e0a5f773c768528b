#!/usr/bin/env python3
"""The HalfCheetah diagnosis table: results/diagnosis/halfcheetah/summary.json and the
markdown table (printed, and written to table.md there), from the per-run JSON that
deploy/bench/diagnosis_halfcheetah.sh leaves, next to the equal-steps comparison's
DARL and GAIL-E rows (results/transfer/equal-steps/halfcheetah-gravity).
Usage: python3 deploy/bench/diagnosis_table.py"""
import glob, json, math, os, re

R = "results/diagnosis/halfcheetah"
TODAY = "results/transfer/equal-steps/halfcheetah-gravity"
ROWS = [
    # (row, description, per-run JSON pattern, learn JSON pattern)
    ("today-darl", "DARL, 20 iterations (equal steps; 20 members)", f"{TODAY}/runs/darl-s*.json", f"{TODAY}/learn/darl-s*.json"),
    ("today-gail-e", "GAIL-E, 100 iterations (equal steps; 100 members)", f"{TODAY}/runs/gail-e-s*.json", f"{TODAY}/learn/gail-e-s*.json"),
    ("a", "DARL, the paper's 100 iterations", f"{R}/runs/a-s*.json", f"{R}/learn/darl-i100-s*.json"),
    ("b", "GAIL-E, 20 iterations", f"{R}/runs/b-s*.json", f"{R}/learn/gail-e-i20-s*.json"),
    ("c", "DARL, 100 iterations, eta = 0", f"{R}/runs/c-s*.json", f"{R}/learn/c-eta0-s*.json"),
    ("d", "DARL, 100 iterations, eta x transition loss = 0.33", f"{R}/runs/d-s*.json", f"{R}/learn/d-eta*-s*.json"),
    ("e", "(a)'s members, D_learner_i over the memory buffer R", f"{R}/runs/e-s*.json", None),
    ("f", "(a)'s members, Eq. 8-11 in logit space", f"{R}/runs/f-s*.json", None),
    ("g", "(a)'s ensemble, B = 200", f"{R}/runs/g-s*.json", None),
    ("h", "DARL, 100 iterations, g_steps 1, d_steps 1", f"{R}/runs/h-s*.json", f"{R}/learn/h-g1d1-s*.json"),
    ("i", "DARL, 100 iterations, D updated on all 5 batches of its iteration", f"{R}/runs/i-s*.json", f"{R}/learn/i-iteration-s*.json"),
    ("n", "(a)'s ensemble, no perturbation (original robot)", f"{R}/runs/n-s*.json", None),
]


def seed_of(p):
    return int(re.search(r"-s(\d+)\.json$", p).group(1))


def mean_se(xs):
    xs = [x for x in xs if x is not None]
    if not xs:
        return None, None
    m = sum(xs) / len(xs)
    if len(xs) < 2:
        return m, None
    v = sum((x - m) ** 2 for x in xs) / (len(xs) - 1)
    return m, math.sqrt(v / len(xs))


def fmt(ms, digits):
    m, se = ms
    if m is None:
        return "–"
    return f"{m:.{digits}f}" + (f" ± {se:.{digits}f}" if se is not None else "")


summary = {"rows": {}, "command": "deploy/bench/diagnosis_halfcheetah.sh runs/bin/darl 3; python3 deploy/bench/diagnosis_table.py"}
for row, desc, runs, learns in ROWS:
    files = sorted(glob.glob(runs), key=seed_of)
    if not files:
        continue
    per = {}
    for p in files:
        r = json.load(open(p))
        s = seed_of(p)
        d = {"rc": r["rc"], "final_return": r["final_return"], "rounds": r["rounds"], "members": r.get("members")}
        mem = f"{R}/members/{row}-s{s}/members.json"
        if os.path.exists(mem):
            m = json.load(open(mem))
            rs = {x["round"]: x for x in m["rounds"]}
            first, last = rs.get(1), rs.get(r["rounds"])
            d["floor_share_round_1"] = first and first["floor_share"]
            d["members_floor_90_round_1"] = first and first["members_floor_90"]
            d["floor_share_last_round"] = last and last["floor_share"]
            d["reward_per_step_round_1"] = first and first["reward_mean"]
            d["reward_per_step_last_round"] = last and last["reward_mean"]
            d["reward_per_step_expert"] = m.get("expert") and m["expert"]["reward_mean"]
        per[s] = d
    if learns:
        for p in glob.glob(learns):
            s = seed_of(p)
            if s in per:
                l = json.load(open(p))
                per[s]["learning_eval_return"] = l.get("eval_true_return")
                per[s]["learning_iterations"] = l.get("iterations")
    col = lambda k: [per[s].get(k) for s in sorted(per)]
    summary["rows"][row] = {
        "description": desc,
        "seeds": sorted(per),
        "rc": mean_se(col("rc")),
        "final_return": mean_se(col("final_return")),
        "learning_eval_return": mean_se(col("learning_eval_return")),
        "floor_share_round_1": mean_se(col("floor_share_round_1")),
        "per_seed": per,
    }

os.makedirs(R, exist_ok=True)
json.dump(summary, open(f"{R}/summary.json", "w"), indent=1)
lines = [
    "| row | run | seeds | RC | final return | learning policy's return | floor share, round 1 | reward/step: round 1 → last → expert |",
    "|---|---|---|---|---|---|---|---|",
]
for row, v in summary["rows"].items():
    per = v["per_seed"]
    rew = []
    for k in ("reward_per_step_round_1", "reward_per_step_last_round", "reward_per_step_expert"):
        rew.append(fmt(mean_se([per[s].get(k) for s in per]), 3))
    lines.append(
        f"| {row} | {v['description']} | {len(v['seeds'])} | {fmt(v['rc'], 2)} | {fmt(v['final_return'], 0)} | "
        f"{fmt(v['learning_eval_return'], 0)} | {fmt(v['floor_share_round_1'], 2)} | {' → '.join(rew)} |"
    )
table = "\n".join(lines) + "\n"
open(f"{R}/table.md", "w").write(table)
print(table)
