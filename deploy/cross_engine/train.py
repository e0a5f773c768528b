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

Resumable: every --checkpoint-every env steps (at the start of a rollout, after PPO's
update) the whole training state goes to <out>.ckpt: the policy and optimizer, SB3's
counters and last observations, the torch, numpy and Python RNGs, VecNormalize's
statistics, the reward wrapper's running return statistics and episode tallies, and
each MuJoCo env's full MjData, time limit and RNG. A run that finds <out>.ckpt goes
on from it and ends exactly as an uninterrupted run (test_resume.py checks it); the
checkpoint is deleted when the run's JSON is written.

Usage: python train.py --task hopper --reward runs/compare/hopper-learn/darl-i100-s0/reward.ensemble
         --seed 0 --steps 1000000 --darl target/release/darl --out results/cross-engine/runs/hopper-darl-s0
"""
from __future__ import annotations

import argparse
import io
import json
import os
import pickle
import random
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


class Checkpoints(BaseCallback):
    """At the start of each rollout past the next multiple of `every` env steps, the
    training state into `path` (written beside it, then renamed); with `stop_at`, the
    process then exits with status 75 once `stop_at` steps are reached, as a session's
    end would stop it (for test_resume.py)."""

    def __init__(self, path: str, every: int, state, stop_at: int | None = None):
        super().__init__()
        self.path, self.every, self.state, self.stop_at = path, every, state, stop_at
        self.next = None

    def _on_training_start(self) -> None:
        self.next = (self.num_timesteps // self.every + 1) * self.every

    def _on_rollout_start(self) -> None:
        if self.num_timesteps < self.next:
            return
        self.next = (self.num_timesteps // self.every + 1) * self.every
        tmp = self.path + ".tmp"
        with open(tmp, "wb") as f:
            pickle.dump(self.state(), f)
        os.replace(tmp, self.path)
        if self.stop_at is not None and self.num_timesteps >= self.stop_at:
            raise SystemExit(75)

    def _on_step(self) -> bool:
        return True


SERVED_STATE = ("_obs", "_actions", "_pairs", "queries", "episodes", "rounds", "_ret", "_ret_count",
                "_ret_mean", "_ret_var", "steps", "_true_sum", "_hat_sum", "_len")


def training_state(model, dummy, norm, served, seconds: float) -> dict:
    """Everything a resumed run needs to go on exactly (see the module's docstring)."""
    buf = io.BytesIO()
    torch.save({"policy": model.policy.state_dict(), "optimizer": model.policy.optimizer.state_dict()}, buf)
    envs = []
    for e in dummy.envs:
        envs.append({"data": pickle.dumps(e.unwrapped.data), "elapsed": e._elapsed_steps,
                     "rng": e.unwrapped.np_random.bit_generator.state})
    return {
        "torch_nets": buf.getvalue(),
        "num_timesteps": model.num_timesteps, "n_updates": model._n_updates, "episode_num": model._episode_num,
        "last_obs": model._last_obs, "last_episode_starts": model._last_episode_starts,
        "last_original_obs": model._last_original_obs,
        "rng": {"torch": torch.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()},
        "norm": {k: getattr(norm, k) for k in ("obs_rms", "ret_rms", "returns", "old_obs", "old_reward")},
        # darl_reward.sb3.DarlRewardRollout's mutable state (test_resume.py fails if one is missed).
        "served": {k: getattr(served, k) for k in SERVED_STATE},
        "dummy": {k: getattr(dummy, k) for k in ("buf_obs", "buf_dones", "buf_rews", "buf_infos", "reset_infos")},
        "envs": envs,
        "seconds": seconds,
    }


def restore(state: dict, model, dummy, norm, served) -> None:
    """Puts `state` (from training_state) into a freshly built run."""
    import mujoco

    nets = torch.load(io.BytesIO(state["torch_nets"]), weights_only=False)
    model.policy.load_state_dict(nets["policy"])
    model.policy.optimizer.load_state_dict(nets["optimizer"])
    model.num_timesteps, model._n_updates = state["num_timesteps"], state["n_updates"]
    model._episode_num = state["episode_num"]
    model._last_obs, model._last_episode_starts = state["last_obs"], state["last_episode_starts"]
    model._last_original_obs = state["last_original_obs"]
    # Reset once, so that every wrapper of every env is past its first reset, then
    # overwrite what the reset changed.
    dummy.reset()
    for e, s in zip(dummy.envs, state["envs"]):
        src = pickle.loads(s["data"])
        mujoco.mj_copyData(e.unwrapped.data, e.unwrapped.model, src)
        e._elapsed_steps = s["elapsed"]
        e.unwrapped.np_random.bit_generator.state = s["rng"]
    for k, v in state["dummy"].items():
        setattr(dummy, k, v)
    for k, v in state["norm"].items():
        setattr(norm, k, v)
    for k, v in state["served"].items():
        setattr(served, k, v)
    torch.set_rng_state(state["rng"]["torch"])
    np.random.set_state(state["rng"]["numpy"])
    random.setstate(state["rng"]["python"])


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--task", required=True, choices=sorted(GYM))
    p.add_argument("--reward", required=True, help="true, or a reward.ensemble")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--steps", type=int, default=1_000_000)
    p.add_argument("--envs", type=int, default=8)
    p.add_argument("--darl", default="target/release/darl")
    p.add_argument("--out", required=True, help="<out>.json")
    p.add_argument("--checkpoint-every", type=int, default=100_000, help="env steps between checkpoints")
    p.add_argument("--stop-at", type=int, default=None,
                   help="for tests: exit (status 75) after the first checkpoint at or past this many env steps")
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
        venv = dummy = DummyVecEnv([lambda: gym.make(GYM[a.task])] * a.envs)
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
        venv = norm = VecNormalize(served, norm_obs=True, norm_reward=False)
        model = PPO("MlpPolicy", venv, seed=a.seed, n_steps=2048 // a.envs, verbose=0, device="cpu")
        ckpt, before, resumed_from = a.out + ".ckpt", 0.0, None
        # What a checkpoint must have been made with to be gone on from.
        run_id = {"task": a.task, "reward": a.reward, "seed": a.seed, "envs": a.envs, "steps": a.steps}
        if os.path.exists(ckpt):
            with open(ckpt, "rb") as f:
                state = pickle.load(f)
            # Checkpoints of session 14's first runs carry no identity: their file name
            # (task, reward, seed) is all there is to go on.
            if state.setdefault("run", run_id) != run_id:
                print(f"{a.out}: its checkpoint is of another run ({state.get('run')}); starting afresh",
                      file=sys.stderr, flush=True)
            else:
                restore(state, model, dummy, norm, served)
                before, resumed_from = state["seconds"], model.num_timesteps
                print(f"{a.out}: going on from its checkpoint at {resumed_from:,} env steps",
                      file=sys.stderr, flush=True)
        t0 = time.monotonic()
        tag = f"{a.task} {'true' if not learned else os.path.basename(os.path.dirname(a.reward))} s{a.seed}"
        progress = Progress(tag, served, a.steps)
        progress.next = (model.num_timesteps // progress.every + 1) * progress.every
        saver = Checkpoints(ckpt, a.checkpoint_every,
                            lambda: {"run": run_id,
                                     **training_state(model, dummy, norm, served, before + time.monotonic() - t0)},
                            a.stop_at)
        model.learn(total_timesteps=a.steps - model.num_timesteps, reset_num_timesteps=resumed_from is None,
                    callback=CallbackList([served.callback(), progress, saver]))
        seconds = before + time.monotonic() - t0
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
            "env_steps": a.steps, "envs": a.envs, "seconds": seconds, "resumed_from": resumed_from,
            "rc": rc(ws), "windows": [{"true_return": t, "learned_return": h} for t, h in ws],
            "episodes": served.episodes, "queries": served.queries,
            "final_return": float(np.mean(finals)), "final_return_se": float(np.std(finals) / np.sqrt(len(finals))),
            "final_returns": finals,
        }
        with open(a.out + ".json", "w") as f:
            json.dump(report, f)
        if os.path.exists(ckpt):
            os.remove(ckpt)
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
