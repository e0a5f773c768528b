"""Gymnasium MuJoCo v4 reference for `darl bench sim`.

Runs one env single-threaded with random actions (resets included) and prints one
JSON line per task with steps_per_sec, plus zero-action fall statistics. Run it in a
throwaway venv outside the project:

    python3 -m venv /tmp/gymvenv && /tmp/gymvenv/bin/pip install "gymnasium[mujoco]==1.*"
    /tmp/gymvenv/bin/python deploy/bench/gymnasium_sim.py --steps 20000
"""
import argparse
import json
import time

import gymnasium as gym
import numpy as np

TASKS = {"hopper": "Hopper-v4", "walker2d": "Walker2d-v4", "halfcheetah": "HalfCheetah-v4", "ant": "Ant-v4",
         "humanoid": "Humanoid-v4"}

ap = argparse.ArgumentParser()
ap.add_argument("--steps", type=int, default=20000)
ap.add_argument("--tasks", default="hopper,walker2d,halfcheetah,ant")
args = ap.parse_args()

for task in args.tasks.split(","):
    env = gym.make(TASKS[task])
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    lo, hi = env.action_space.low, env.action_space.high
    episodes, t0 = 0, time.perf_counter()
    for _ in range(args.steps):
        _, _, term, trunc, _ = env.step(rng.uniform(lo, hi).astype(np.float32))
        if term or trunc:
            episodes += 1
            env.reset()
    dt = time.perf_counter() - t0
    # Zero-action episode lengths (how long the robot takes to fall), 10 seeds.
    falls = []
    for s in range(10):
        env.reset(seed=s)
        n = 0
        while True:
            _, _, term, trunc, _ = env.step(np.zeros_like(lo))
            n += 1
            if term or trunc:
                break
        falls.append(n)
    print(json.dumps({
        "task": task, "engine": "gymnasium-mujoco", "envs": 1, "steps": args.steps,
        "steps_per_sec": args.steps / dt, "random_mean_length": args.steps / max(episodes, 1),
        "zero_action_length_mean": float(np.mean(falls)),
    }))
