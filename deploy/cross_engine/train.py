#!/usr/bin/env python3
"""Cross-engine transfer (issue 20): Stable-Baselines3 PPO trains on Gymnasium's MuJoCo
robot with a reward learned on our rapier robot, served by `darl serve` through
darl_reward.sb3.DarlRewardRollout, or on MuJoCo's true reward (the oracle).

One run = (task, reward, seed): `--reward true` or an ensemble file. PPO: SB3's
defaults (n_steps 2048 over --envs envs, 10 epochs, batch 64, lr 3e-4), observations
normalized by VecNormalize; rewards through darl_reward.sb3.DarlRewardRollout (one
batched query per rollout, scaled by the running std of the discounted return),
the oracle's true rewards through the same path. Logged: every finished episode's true
MuJoCo return and its return under the served reward; RC computed as ours
(deploy/src/consistency.rs): rollouts merged into windows of at least 10,000
finished-episode steps (a window closes only at the end of a rollout), the fraction
of consecutive windows where both returns move the same way; the
final deterministic true return over 10 episodes. Writes <out>.json.

Usage: python train.py --task hopper --reward runs/compare/hopper-learn/darl-i100-s0/reward.ensemble
         --seed 0 --steps 1000000 --darl target/release/darl --out results/cross-engine/runs/hopper-darl-s0
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import uuid

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from darl_reward import RewardClient
from darl_reward.sb3 import DarlRewardRollout
from darl_reward.wrappers import MUJOCO_ACTIONS_TO_RAPIER, MUJOCO_TO_RAPIER

GYM = {
    "hopper": "Hopper-v4",
    "halfcheetah": "HalfCheetah-v4",
    "walker2d": "Walker2d-v4",
    "ant": "Ant-v4",
    "humanoid": "Humanoid-v4",
}
WINDOW_STEPS = 10_000


def windows(rounds):
    """(J^r, J^r_hat) per window: consecutive rollouts merged until their finished
    episodes hold >= WINDOW_STEPS steps (consistency.rs's `windows`)."""
    out, acc = [], {"episodes": 0, "length_sum": 0, "true_return_sum": 0.0, "learned_return_sum": 0.0}
    for r in rounds:
        for k in acc:
            acc[k] += r[k]
        if acc["episodes"] > 0 and acc["length_sum"] >= WINDOW_STEPS:
            n = acc["episodes"]
            out.append((acc["true_return_sum"] / n, acc["learned_return_sum"] / n))
            acc = {k: 0 * v for k, v in acc.items()}
    return out


def rc(ws):
    """Eq. 12 over consecutive windows (None with fewer than two), as reward_consistency."""
    if len(ws) < 2:
        return None
    return float(np.mean([(b[0] - a[0]) * (b[1] - a[1]) > 0 for a, b in zip(ws, ws[1:])]))


class Progress(BaseCallback):
    """A line on stderr every `every` env steps: steps, seconds, and the mean true
    MuJoCo return of the episodes that ended in the last five rollouts."""

    def __init__(self, tag: str, served: DarlRewardRollout, total: int, every: int = 50_000):
        super().__init__()
        self.tag, self.served, self.total, self.every = tag, served, total, every
        self.next, self.t0 = every, time.monotonic()

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.next:
            self.next += self.every
            recent = self.served.rounds[-5:]
            n = sum(r["episodes"] for r in recent)
            ret = sum(r["true_return_sum"] for r in recent) / n if n else float("nan")
            print(f"{self.tag}: {self.num_timesteps:,}/{self.total:,} env steps, "
                  f"{time.monotonic() - self.t0:.0f} s, recent true return {ret:.1f}",
                  file=sys.stderr, flush=True)
        return True


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--task", required=True, choices=sorted(GYM))
    p.add_argument("--reward", required=True, help="true, or a reward.ensemble")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--steps", type=int, default=1_000_000)
    p.add_argument("--envs", type=int, default=8)
    p.add_argument("--darl", default="target/release/darl")
    p.add_argument("--out", required=True, help="<out>.json")
    a = p.parse_args()
    # One thread: these nets (64x64) gain nothing from a second one, and on a shared
    # machine torch's idle threads spin (a 4,096-step run took 55 s of CPU with the
    # default, beside other work).
    torch.set_num_threads(1)
    learned = a.reward != "true"
    server = client = None
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    tmp = tempfile.mkdtemp(prefix="darl-xe-")
    try:
        venv = DummyVecEnv([lambda: gym.make(GYM[a.task])] * a.envs)
        if learned:
            prefix, root, ready = "xe" + uuid.uuid4().hex[:10], os.path.join(tmp, "iox"), os.path.join(tmp, "ready")
            log = open(a.out + ".serve.log", "w")
            server = subprocess.Popen([a.darl, "serve", "--ensemble", a.reward, "--prefix", prefix,
                                       "--root", root, "--ready-file", ready],
                                      stdout=subprocess.DEVNULL, stderr=log, text=True)
            t0 = time.monotonic()
            while not os.path.exists(ready):
                if server.poll() is not None or time.monotonic() - t0 > 60:
                    raise SystemExit(f"darl serve did not start: see {a.out}.serve.log")
                time.sleep(0.05)
            client = RewardClient(prefix=prefix, root=root, timeout=60)
        # The Humanoid's actions are MuJoCo's ctrl in [-0.4, 0.4]; ours are in [-1, 1].
        served = DarlRewardRollout(
            venv, client, obs_fn=MUJOCO_TO_RAPIER[a.task], act_fn=MUJOCO_ACTIONS_TO_RAPIER[a.task]
        )
        venv = VecNormalize(served, norm_obs=True, norm_reward=False)
        model = PPO("MlpPolicy", venv, seed=a.seed, n_steps=2048 // a.envs, verbose=0, device="cpu")
        t0 = time.monotonic()
        tag = f"{a.task} {'true' if not learned else os.path.basename(os.path.dirname(a.reward))} s{a.seed}"
        progress = Progress(tag, served, a.steps)
        model.learn(total_timesteps=a.steps, callback=CallbackList([served.callback(), progress]))
        seconds = time.monotonic() - t0
        # The final policy, deterministic, on MuJoCo's true reward.
        venv.training = False
        env = gym.make(GYM[a.task])
        finals = []
        for ep in range(10):
            o, _ = env.reset(seed=10_000 + ep)
            done, ret = False, 0.0
            while not done:
                act, _ = model.predict(venv.normalize_obs(o[None]), deterministic=True)
                o, r, term, trunc, _ = env.step(act[0])
                ret, done = ret + r, term or trunc
            finals.append(ret)
        ws = windows(served.rounds)
        report = {
            "task": a.task, "gymnasium": GYM[a.task], "reward": a.reward, "seed": a.seed,
            "env_steps": a.steps, "envs": a.envs, "seconds": seconds,
            "rc": rc(ws), "windows": [{"true_return": t, "learned_return": h} for t, h in ws],
            "episodes": served.episodes, "queries": served.queries,
            "final_return": float(np.mean(finals)), "final_return_se": float(np.std(finals) / np.sqrt(len(finals))),
            "final_returns": finals,
        }
        with open(a.out + ".json", "w") as f:
            json.dump(report, f)
        print(json.dumps({k: report[k] for k in ("task", "reward", "seed", "rc", "final_return", "seconds")}))
    finally:
        if client is not None:
            client.close()
        if server is not None:
            server.send_signal(signal.SIGINT)
            try:
                server.wait(timeout=10)
            except subprocess.TimeoutExpired:
                server.kill()


if __name__ == "__main__":
    main()
