#!/usr/bin/env python3
"""Prints the transfer tables of docs/transfer.md from <dir>/*/summary.json (default
results/transfer; the equal-steps comparisons are in results/transfer/equal-steps):
reward consistency (the paper's Table 1 layout) and final true return.
Usage: python3 deploy/bench/transfer_table.py [dir]"""
import json, glob, os, sys

PAPER_RC = {  # the paper's Table 1 (gravity transfer, MuJoCo), for reference
    "hopper": {"darl": "0.94 ± 0.01", "gail": "0.83 ± 0.06", "gail-e": "0.87 ± 0.02", "airl-so": "0.57 ± 0.03"},
    "halfcheetah": {"darl": "0.96 ± 0.01", "gail": "0.50 ± 0.11", "gail-e": "0.76 ± 0.09", "airl-so": "0.35 ± 0.05"},
}
METHODS = ["darl", "gail", "gail-e", "airl-so", "oracle", "transferred_policy"]


def pm(m, key, digits):
    v, se = m.get(f"{key}_mean"), m.get(f"{key}_se")
    if v is None:
        return "–"
    return f"{v:.{digits}f}" + (f" ± {se:.{digits}f}" if se is not None else "")


def extra_seeds(m, row_seeds):
    """Marks a cell whose method has more seeds than the row's count."""
    n = len(m["seeds"])
    return f" ({n} seeds)" if n != row_seeds else ""


ROOT = sys.argv[1] if len(sys.argv) > 1 else "results/transfer"
summaries = [json.load(open(p)) for p in sorted(glob.glob(f"{ROOT}/*/summary.json"))]
print("Reward consistency RC (Eq. 12), mean ± standard error over seeds; the paper's gravity value in brackets:\n")
print("| task | perturb | seeds | " + " | ".join(METHODS[:4]) + " |")
print("|---|---|---|" + "---|" * 4)
for s in summaries:
    ms = s["methods"]
    seeds = min((len(ms[k]["seeds"]) for k in METHODS[:4] if k in ms), default=0)
    cells = []
    for k in METHODS[:4]:
        c = pm(ms[k], "rc", 2) + extra_seeds(ms[k], seeds) if k in ms else "–"
        paper = PAPER_RC.get(s["task"], {}).get(k) if s["perturb"] == "gravity" else None
        cells.append(c + (f" [{paper}]" if paper else ""))
    print(f"| {s['task']} | {s['perturb']} | {seeds} | " + " | ".join(cells) + " |")
print("\nFinal true return of the fresh policy (deterministic, the 20 perturbed envs), mean ± standard error; normalized (best 1, worst 0) in brackets:\n")
print("| task | perturb | " + " | ".join(METHODS) + " |")
print("|---|---|" + "---|" * len(METHODS))
for s in summaries:
    ms = s["methods"]
    seeds = min((len(ms[k]["seeds"]) for k in METHODS if k in ms), default=0)
    cells = []
    for k in METHODS:
        if k not in ms:
            cells.append("–")
            continue
        m = ms[k]
        se = f" ± {m['return_se']:.0f}" if m.get("return_se") is not None else ""
        cells.append(f"{m['return_mean']:.0f}{se} [{m['normalized_return']:.2f}]{extra_seeds(m, seeds)}")
    print(f"| {s['task']} | {s['perturb']} | " + " | ".join(cells) + " |")

# The paper's claims, checked per comparison on the numbers above (DARL against the
# other learned rewards; "within se" when the gap is smaller than the two standard
# errors combined).
LEARNED = ["darl", "gail", "gail-e", "airl-so"]


def gap_note(a, b, key):
    se = [m.get(f"{key}_se") for m in (a, b)]
    if None in se:
        return ""
    d = abs(a[f"{key}_mean"] - b[f"{key}_mean"])
    return " (within se)" if d < (se[0] ** 2 + se[1] ** 2) ** 0.5 else ""


print("\nThe paper's claims, per comparison (computed from the tables above):\n")
for s in summaries:
    ms = s["methods"]
    if "darl" not in ms:
        continue
    d = ms["darl"]
    name = f"{s['task']} {s['perturb']}"
    others = [k for k in LEARNED if k != "darl" and k in ms]
    best_rc = max(others, key=lambda k: ms[k]["rc_mean"], default=None)
    ok = d["rc_mean"] >= 0.92 and all(d["rc_mean"] > ms[k]["rc_mean"] for k in others)
    line = f"- {name}, RC (Table 1: DARL ≥ 0.92 and above every other method): "
    line += "holds" if ok else "fails"
    line += f"; DARL {d['rc_mean']:.2f}"
    if best_rc:
        line += f", best other {best_rc} {ms[best_rc]['rc_mean']:.2f}{gap_note(d, ms[best_rc], 'rc')}"
    print(line + ".")
    best_ret = max(others, key=lambda k: ms[k]["return_mean"], default=None)
    ok = all(d["return_mean"] > ms[k]["return_mean"] for k in others)
    line = f"- {name}, final return (Fig. 3: DARL the best learned reward): "
    line += "holds" if ok else "fails"
    line += f"; DARL {d['return_mean']:.0f}"
    if best_ret:
        line += f", best other {best_ret} {ms[best_ret]['return_mean']:.0f}{gap_note(d, ms[best_ret], 'return')}"
    print(line + ".")
    if "transferred_policy" in ms:
        t = ms["transferred_policy"]
        ok = d["return_mean"] > t["return_mean"]
        print(f"- {name}, final return (Fig. 3: DARL above the transferred policy): "
              + ("holds" if ok else "fails")
              + f"; DARL {d['return_mean']:.0f}, transferred policy {t['return_mean']:.0f}{gap_note(d, t, 'return')}.")
