#!/usr/bin/env python3
"""Do our rapier robots' observations mean what Gymnasium MuJoCo v4's mean?

For each task: our shipped expert runs one episode in our robot from the model's
exact initial state (`darl rollout --reset-noise 0 --trace`); its actions are then
replayed open-loop in Gymnasium's MuJoCo robot from the same state
(`reset_noise_scale=0`). Two engines drift apart within steps, so the check is
about meaning, not values: the initial observations must agree, and over the first
`--steps` steps every dimension must move the same way in both (Pearson correlation
of the two trajectories over the first 10 steps, per dimension; a dimension that
stays put in both, like a joint held at its limit, must stay at the same value).
A swapped, offset or mis-signed dimension fails. Writes layout_check.json and one
PNG per task (both trajectories of every dimension) into --out.

Usage: python layout_check.py --darl target/release/darl --out results/cross-engine
(in a venv with gymnasium[mujoco], matplotlib and this checkout's darl-reward package,
whose MUJOCO_TO_RAPIER mapping the comparison applies to MuJoCo's observations:
deploy/cross_engine/run.sh makes one)
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import tempfile

import gymnasium as gym
import numpy as np
from darl_reward.wrappers import MUJOCO_TO_RAPIER

TASKS = {
    "hopper": ("Hopper-v4", ["z", "pitch", "thigh", "leg", "foot",
                             "vx", "vz", "v_pitch", "v_thigh", "v_leg", "v_foot"]),
    "halfcheetah": ("HalfCheetah-v4", ["z", "pitch", "bthigh", "bshin", "bfoot", "fthigh", "fshin",
                                       "ffoot", "vx", "vz", "v_pitch", "v_bthigh", "v_bshin",
                                       "v_bfoot", "v_fthigh", "v_fshin", "v_ffoot"]),
    "walker2d": ("Walker2d-v4", ["z", "pitch", "thigh", "leg", "foot", "thigh_l", "leg_l", "foot_l",
                                 "vx", "vz", "v_pitch", "v_thigh", "v_leg", "v_foot", "v_thigh_l",
                                 "v_leg_l", "v_foot_l"]),
    "ant": ("Ant-v4", ["z", "qw", "qx", "qy", "qz", "hip_1", "ankle_1", "hip_2", "ankle_2", "hip_3",
                       "ankle_3", "hip_4", "ankle_4", "vx", "vy", "vz", "wx", "wy", "wz",
                       "v_hip_1", "v_ankle_1", "v_hip_2", "v_ankle_2", "v_hip_3", "v_ankle_3",
                       "v_hip_4", "v_ankle_4"]),
}
# Pass marks per dimension: the same initial value, and the two trajectories move
# together (correlation over the first EARLY steps, before the engines drift apart,
# or over all the steps compared), or both stay within STATIC over the first EARLY
# steps (a joint held at its limit, a velocity at its clip) and agree within STATIC.
EARLY = 10
MIN_CORR = 0.5
STATIC = 0.02


def ours(darl: str, task: str, steps: int):
    with tempfile.TemporaryDirectory() as d:
        trace = os.path.join(d, "trace.csv")
        subprocess.run([darl, "rollout", "--task", task, "--policy", f"data/experts/{task}/policy.bin",
                        "--episodes", "1", "--reset-noise", "0", "--trace", trace],
                       check=True, capture_output=True)
        with open(trace) as f:
            rows = list(csv.DictReader(f))
    rows = rows[: steps + 1]
    obs_keys = [k for k in rows[0] if k.startswith("obs_")]
    act_keys = [k for k in rows[0] if k.startswith("act_")]
    obs = np.array([[float(r[k]) for k in obs_keys] for r in rows])
    act = np.array([[float(r[k]) for k in act_keys] for r in rows])
    rew = np.array([float(r["reward"]) for r in rows])
    return obs, act, rew


def mujoco(gym_id: str, actions: np.ndarray):
    env = gym.make(gym_id, reset_noise_scale=0.0)
    o, _ = env.reset(seed=0)
    obs, rew = [o], []
    for a in actions:
        o, r, term, trunc, _ = env.step(a)
        obs.append(o)
        rew.append(r)
        if term or trunc:
            break
    return np.array(obs), np.array(rew)


def corr(a: np.ndarray, b: np.ndarray) -> float:
    if a.std() < 1e-9 or b.std() < 1e-9:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--darl", default="target/release/darl")
    p.add_argument("--out", default="results/cross-engine")
    p.add_argument("--steps", type=int, default=30)
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    version = subprocess.run([a.darl, "--version"], capture_output=True, text=True).stdout.strip()
    report = {"darl": version, "gymnasium": gym.__version__, "steps": a.steps, "early": EARLY,
              "min_corr": MIN_CORR, "static": STATIC, "tasks": {}}
    for task, (gym_id, names) in TASKS.items():
        o_ours, act, r_ours = ours(a.darl, task, a.steps)
        o_mj, r_mj = mujoco(gym_id, act[: a.steps])
        # The mapping the cross-engine runs serve MuJoCo's states through: the check
        # is of what the reward will see (the raw difference stays in the report).
        raw_init = o_mj[0].copy()
        if MUJOCO_TO_RAPIER[task] is not None:
            o_mj = MUJOCO_TO_RAPIER[task](o_mj)
        n = min(len(o_ours), len(o_mj))
        init_diff = np.abs(o_ours[0] - o_mj[0])
        e = min(EARLY + 1, n)
        dims = []
        for d, name in enumerate(names):
            a_o, a_m = o_ours[1:e, d], o_mj[1:e, d]
            static = np.ptp(a_o) < STATIC and np.ptp(a_m) < STATIC
            c_early, c_all = corr(a_o, a_m), corr(o_ours[1:n, d], o_mj[1:n, d])
            passed = bool(init_diff[d] < 1e-5 and (
                (static and np.abs(a_o - a_m).max() < STATIC)
                or c_early >= MIN_CORR or c_all >= MIN_CORR))
            dims.append({"dim": d, "name": name, "init_ours": float(o_ours[0, d]),
                         "init_mujoco": float(o_mj[0, d]), "init_mujoco_raw": float(raw_init[d]), "corr_early": c_early,
                         "corr_all": c_all, "static": bool(static),
                         "agrees": passed})
        report["tasks"][task] = {
            "gymnasium": gym_id, "mapping": "z + 0.7" if MUJOCO_TO_RAPIER[task] is not None else None, "steps_compared": n - 1, "early_steps": e - 1,
            "reward_corr_early": corr(r_ours[: e - 1], r_mj[: e - 1]), "dims": dims,
            "layouts_agree": all(x["agrees"] for x in dims),
            "failing_dims": [x["name"] for x in dims if not x["agrees"]],
        }
        cols = 6
        rows = (len(names) + cols - 1) // cols
        fig, axes = plt.subplots(rows, cols, figsize=(3 * cols, 2.2 * rows), squeeze=False)
        for d, name in enumerate(names):
            ax = axes[d // cols][d % cols]
            ax.plot(o_ours[:n, d], label="ours (rapier)")
            ax.plot(o_mj[:n, d], "--", label="MuJoCo")
            ax.axvline(EARLY, color="grey", lw=0.5)
            mark = "" if dims[d]["agrees"] else " DIFFERS"
            ax.set_title(f"{d}: {name} (r={dims[d]['corr_early']:.2f}){mark}", fontsize=9)
        for k in range(len(names), rows * cols):
            axes[k // cols][k % cols].axis("off")
        axes[0][0].legend(fontsize=7)
        fig.suptitle(f"{task}: our expert's actions replayed open-loop in {gym_id}, first {n - 1} steps")
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, f"layout_{task}.png"), dpi=80)
        plt.close(fig)
        print(json.dumps({task: report["tasks"][task]["layouts_agree"],
                          "failing": report["tasks"][task]["failing_dims"]}))
    with open(os.path.join(a.out, "layout_check.json"), "w") as f:
        json.dump(report, f, indent=1)


if __name__ == "__main__":
    main()
