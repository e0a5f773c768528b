"""The Stable-Baselines3 wrapper (skipped where stable-baselines3 is not installed:
it needs PyTorch, which the package's own tests do not pull in)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

from darl_reward import RewardClient  # noqa: E402
from darl_reward.sb3 import DarlRewardSb3VecWrapper  # noqa: E402

from test_wrappers import Toy  # noqa: E402


def test_the_sb3_wrapper_serves_every_step_and_keeps_the_true_reward(server):
    with RewardClient(prefix=server.prefix, root=server.root) as c:
        venv = DarlRewardSb3VecWrapper(DummyVecEnv([lambda n=n: Toy(length=2 + n) for n in range(3)]), c)
        obs = venv.reset()
        rng = np.random.default_rng(2)
        ended = 0
        for _ in range(6):
            a = rng.uniform(-1, 1, (3, 3)).astype(np.float32)
            want, _ = c.rewards(np.asarray(obs, np.float32), a)
            obs, r, dones, infos = venv.step(a)
            assert r.tolist() == want.tolist()
            assert [i["true_reward"] for i in infos] == [1.0] * 3
            ended += int(dones.sum())
        assert ended > 0


def test_ppo_gets_one_query_per_rollout(server):
    from stable_baselines3 import PPO

    from darl_reward.sb3 import DarlRewardRollout

    with RewardClient(prefix=server.prefix, root=server.root) as c:
        venv = DarlRewardRollout(DummyVecEnv([lambda n=n: Toy(length=2 + n) for n in range(3)]), c)
        model = PPO("MlpPolicy", venv, n_steps=8, batch_size=12, n_epochs=1, seed=0, device="cpu")
        model.learn(total_timesteps=48, callback=venv.callback())
        # 2 rollouts of 8 steps x 3 envs: 2 queries of 24 pairs, none per step.
        assert venv.queries == 2
        assert model.rollout_buffer.rewards.shape == (8, 3)
        assert np.abs(model.rollout_buffer.rewards).sum() > 0
        assert venv.episodes and all(e["true_return"] == e["length"] for e in venv.episodes)
        assert all(np.isfinite(e["learned_return"]) for e in venv.episodes)
    stats = server.stop()
    assert stats["answered"] == 2 and stats["pairs"] == 48, stats


class Ticking(Toy):
    """Toy with reward 10·env + t (position-dependent), truncated by a TimeLimit."""

    def __init__(self, env_id: int):
        super().__init__(length=100)
        self.env_id = env_id

    def step(self, action):
        o, _, _, _, info = super().step(action)
        return o, 10.0 * self.env_id + self.t, False, False, info


def test_relabel_writes_the_scaled_rewards_over_the_bootstrap_and_recomputes_advantages():
    import gymnasium as gym
    from stable_baselines3 import PPO

    from darl_reward.sb3 import DarlRewardRollout

    # client=None: the env's own (position-dependent) reward through the relabel path.
    envs = [lambda i=i: gym.wrappers.TimeLimit(Ticking(i), max_episode_steps=5) for i in range(2)]
    venv = DarlRewardRollout(DummyVecEnv(envs), None)
    model = PPO("MlpPolicy", venv, n_steps=8, batch_size=16, n_epochs=1, seed=0, device="cpu",
                gamma=0.9, gae_lambda=0.8)
    seen = {}

    def grab(buffer, values, dones):
        # What the buffer held before relabel: SB3's bootstrap only (the rewards were 0).
        seen["before"] = buffer.rewards.copy()

    real = venv.relabel

    def spy(buffer, last_values, last_dones, gamma):
        grab(buffer, last_values, last_dones)
        served = real(buffer, last_values, last_dones, gamma)
        seen["served"], seen["after"] = served, buffer.rewards.copy()
        seen["returns"], seen["adv"], seen["values"] = buffer.returns.copy(), buffer.advantages.copy(), buffer.values.copy()
        seen["starts"], seen["last"] = buffer.episode_starts.copy(), (last_values.clone(), last_dones.copy())
        return served

    venv.relabel = spy
    model.learn(total_timesteps=16, callback=venv.callback())
    served = seen["served"]
    # Rows are steps, columns envs: env i's reward is 10·i + t, t = 1..5 then again.
    t = np.array([1, 2, 3, 4, 5, 1, 2, 3], dtype=float)
    assert served.tolist() == np.stack([t, 10 + t], axis=1).tolist()
    # Truncated steps (t = 5) carry SB3's bootstrap, the others nothing.
    assert (seen["before"][[0, 1, 2, 3, 5, 6, 7]] == 0).all() and (seen["before"][4] != 0).all()
    scale = (seen["after"] - seen["before"]) / served
    assert np.allclose(scale, scale[0, 0]) and scale[0, 0] > 0
    # GAE recomputed from the new rewards (SB3's own recursion, written out).
    last_values, last_dones = seen["last"]
    adv, last = np.zeros_like(served), np.zeros(2)
    for k in reversed(range(8)):
        if k == 7:
            nonterm, next_v = 1.0 - last_dones.astype(float), last_values.numpy().flatten()
        else:
            nonterm, next_v = 1.0 - seen["starts"][k + 1], seen["values"][k + 1]
        delta = seen["after"][k] + 0.9 * next_v * nonterm - seen["values"][k]
        last = delta + 0.9 * 0.8 * nonterm * last
        adv[k] = last
    assert np.allclose(seen["adv"], adv, atol=1e-5)
    assert np.allclose(seen["returns"], adv + seen["values"], atol=1e-5)
    # The per-rollout sums for RC: env 0's and env 1's first episodes ended in it.
    r = venv.rounds[0]
    assert r["episodes"] == 2 and r["length_sum"] == 10
    assert r["true_return_sum"] == r["learned_return_sum"] == (1 + 2 + 3 + 4 + 5) + (11 + 12 + 13 + 14 + 15)
