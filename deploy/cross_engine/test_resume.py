#!/usr/bin/env python3
"""Checks that train.py's resume is exact: one run of --steps straight through, and
one stopped after its checkpoint at half of them (as a session's end would stop it)
and started again, must end with the same report (every window, episode and final
return), seconds and resumed_from aside; and a checkpoint of another run (another
seed) must not be gone on from. Uses the oracle (true reward: no server).
Usage: $VENV/bin/python deploy/cross_engine/test_resume.py [--task hopper] [--steps 8192]"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--task", default="hopper")
    p.add_argument("--steps", type=int, default=8192)
    a = p.parse_args()
    half = a.steps // 2
    d = tempfile.mkdtemp(prefix="darl-xe-resume-")
    base = [sys.executable, os.path.join(HERE, "train.py"), "--task", a.task, "--reward", "true",
            "--seed", "3", "--steps", str(a.steps), "--checkpoint-every", str(half)]
    whole, parts = os.path.join(d, "whole"), os.path.join(d, "parts")
    subprocess.run(base + ["--out", whole], check=True, stdout=subprocess.DEVNULL)
    stopped = subprocess.run(base + ["--out", parts, "--stop-at", str(half)], stdout=subprocess.DEVNULL)
    if stopped.returncode != 75 or not os.path.exists(parts + ".ckpt") or os.path.exists(parts + ".json"):
        print(f"FAIL: the stopped run exited {stopped.returncode} without its checkpoint alone")
        return 1
    # A checkpoint of another run (here another seed) is not gone on from.
    other = os.path.join(d, "other")
    shutil.copy(parts + ".ckpt", other + ".ckpt")
    seed4 = [("4" if prev == "--seed" else v) for prev, v in zip([None, *base], base)]
    o = subprocess.run(seed4 + ["--out", other, "--stop-at", str(half)],
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if o.returncode != 75 or "starting afresh" not in o.stderr:
        print(f"FAIL: another run's checkpoint was not refused (exit {o.returncode})")
        return 1
    subprocess.run(base + ["--out", parts], check=True, stdout=subprocess.DEVNULL)
    x, y = (json.load(open(f + ".json")) for f in (whole, parts))
    if os.path.exists(parts + ".ckpt"):
        print("FAIL: the finished run left its checkpoint")
        return 1
    if y["resumed_from"] != half or x["resumed_from"] is not None:
        print(f"FAIL: resumed_from {x['resumed_from']} / {y['resumed_from']}, expected None / {half}")
        return 1
    for k in ("seconds", "resumed_from"):
        x.pop(k), y.pop(k)
    if x != y:
        diff = [k for k in x if x[k] != y.get(k)]
        print(f"FAIL: the resumed run differs in {diff}")
        return 1
    print(f"ok: {a.task}, {a.steps} steps, resumed at {half}: {len(x['episodes'])} episodes and "
          f"final return {x['final_return']:.3f} equal")
    return 0


if __name__ == "__main__":
    sys.exit(main())
