#!/usr/bin/env python3
"""Prints the table of results/diagnosis/hopper/README.md's "Remedies tried" section:
Table 1's DARL transfer runs (gravity, B = 200) on Hopper and Walker2d beside the same
runs on reformed ensembles (remedies.sh) and on DARL rewards learned at the η rule
(eta_rule.sh), each as RC and final true return per seed, then mean ± standard error.
With --write, the table replaces the block between the README's remedies markers.
Usage: python3 deploy/bench/diagnosis_remedies.py [--write] [results/diagnosis/hopper]"""
import json, os, statistics, sys

WRITE = "--write" in sys.argv[1:]
ARGS = [a for a in sys.argv[1:] if a != "--write"]
ROOT = ARGS[0] if ARGS else "results/diagnosis/hopper"
TABLE1 = "results/transfer/table1/{task}-gravity/runs/darl-s{seed}.json"
ROWS = [
    ("hopper", "Table 1's DARL (paper η 0.2, D_learner_i over the member's batch)", TABLE1),
    ("hopper", "the same members, D_learner_i over the memory buffer R", ROOT + "/remedies/buffer-s{seed}.json"),
    ("hopper", "the same members, Eq. 8-11 in logit space", ROOT + "/remedies/logit-s{seed}.json"),
    ("hopper", "DARL relearned at the η rule, η = 0.3143", ROOT + "/eta-rule/hopper-eta0.3143-s{seed}.json"),
    ("hopper", "DARL relearned with g_steps 1 (GAIL-E's schedule, 1M env steps)", ROOT + "/gsteps1/hopper-g1-s{seed}.json"),
    ("walker2d", "Table 1's DARL (paper η 0.1)", TABLE1),
    ("walker2d", "DARL relearned at the η rule, η = 0.2925", ROOT + "/eta-rule/walker2d-eta0.2925-s{seed}.json"),
]


def mean_se(xs):
    if not xs:
        return "–"
    m = statistics.fmean(xs)
    se = statistics.stdev(xs) / len(xs) ** 0.5 if len(xs) > 1 else None
    return f"{m:.2f}" + (f" ± {se:.2f}" if se is not None else "") if abs(m) < 10 else \
        f"{m:.0f}" + (f" ± {se:.0f}" if se is not None else "")


lines = ["| robot | reward | seeds | RC per seed | RC | final return per seed | final return | learner's own return |",
         "|---|---|---|---|---|---|---|---|"]
for task, name, pattern in ROWS:
    runs = []
    for seed in range(3):
        p = pattern.format(task=task, seed=seed)
        if os.path.exists(p):
            runs.append((seed, json.load(open(p)), p))
    if not runs:
        continue
    rc = [r["rc"] for _, r, _ in runs]
    fin = [r["final_return"] for _, r, _ in runs]
    own = []
    for seed, _, p in runs:
        learn = p.replace(".json", "-learn.json")
        if pattern == TABLE1:
            learn = f"runs/compare/{task}-learn/darl-i100-s{seed}/learn.json"
        if os.path.exists(learn):
            own.append(json.load(open(learn))["eval_true_return"])
    lines.append(f"| {task} | {name} | {len(runs)} | {' / '.join(f'{x:.2f}' for x in rc)} | {mean_se(rc)} | "
                 f"{' / '.join(f'{x:.0f}' for x in fin)} | {mean_se(fin)} | "
                 f"{' / '.join(f'{x:.0f}' for x in own) if own else '–'} |")
table = "\n".join(lines) + "\n"
if not WRITE:
    print(table, end="")
else:
    path = os.path.join(ROOT, "README.md")
    text = open(path).read()
    begin, end = "<!-- remedies:begin", "<!-- remedies:end -->"
    a, b = text.find(begin), text.find(end)
    if a < 0 or b < a:
        raise SystemExit(f"{path}: no remedies block ({begin} ... {end})")
    a = text.index("\n", a) + 1
    open(path, "w").write(text[:a] + table + text[b:])
