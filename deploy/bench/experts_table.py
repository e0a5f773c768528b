"""Prints the expert table of docs/experts.md from data/experts/<task>/{eval,demos}.json."""
import json, pathlib
PAPER = {"hopper": 3315.92, "walker2d": 3272.10, "halfcheetah": 3930.16, "ant": 2958.42, "humanoid": 6624}
TARGET = {"hopper": 2500, "walker2d": 2500, "halfcheetah": 2000, "ant": 1500, "humanoid": 4000}
root = pathlib.Path(__file__).resolve().parents[2] / "data" / "experts"
print("| task | eval return (5 ep., deterministic) | demo return (episodes) | demo lengths | target | paper's expert |")
print("|---|---|---|---|---|---|")
for t in ["hopper", "walker2d", "halfcheetah", "ant", "humanoid", "energylim-hopper", "energylim-walker2d", "energylim-halfcheetah", "energylim-ant"]:
    d = root / t
    if not (d / "eval.json").exists():
        print(f"| {t} | not trained yet | | | | |"); continue
    e = json.loads((d / "eval.json").read_text()); m = json.loads((d / "demos.json").read_text())
    lens = sorted(set(m["lengths"]))
    print(f"| {t} | {e['mean_return']:.0f} ± {e['std_return']:.0f} | {m['mean_return']:.0f} ({m['episodes']}) | {', '.join(map(str, lens))} | {TARGET.get(t, '-')} | {PAPER.get(t, '-')} |")
