#!/usr/bin/env python3
"""Crates whose enabled features differ between `cargo build --release` (darl
alone) and `cargo test --workspace` (darl-bridge with zenoh too). Any difference
makes the test command rebuild that crate and everything above it; fix it with a
line in deploy/Cargo.toml's feature-alignment block. Exit 1 when there is one."""
import subprocess, sys

def features(args):
    out = subprocess.run(
        ["cargo", "tree", "-e", "normal,build", "--prefix", "none", "--format", "{p}|{f}", *args],
        check=True, capture_output=True, text=True).stdout
    seen = {}
    for line in out.splitlines():
        if "|" not in line:
            continue
        pkg, feats = line.split("|", 1)
        pkg = pkg.split(" (")[0]
        seen.setdefault(pkg, set()).add(feats.replace("(*)", "").strip())
    return seen

alone = features(["-p", "darl-deploy"])
workspace = features(["--workspace"])
# A crate may be built more than once (for the target and for build scripts);
# each of darl's builds of it must be one the workspace makes too. (The workspace
# may add builds of its own: those are new units, not rebuilds.)
drift = [(p, sorted(alone[p]), sorted(workspace[p]))
         for p in sorted(set(alone) & set(workspace))
         if not alone[p] <= workspace[p] and not p.startswith("darl-")]
for p, a, w in drift:
    print(f"{p}: darl alone {a}, workspace {w}")
print(f"feature drift: {len(drift)} crate(s)")
sys.exit(1 if drift else 0)
