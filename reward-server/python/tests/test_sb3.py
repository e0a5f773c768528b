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
