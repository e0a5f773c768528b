"""The Gymnasium wrappers on a toy env of Hopper's shapes, against direct queries."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from darl_reward import DarlRewardVecWrapper, DarlRewardWrapper, RewardClient, RewardError
from darl_reward.wrappers import MUJOCO_ACTIONS_TO_RAPIER, MUJOCO_TO_RAPIER


class Toy(gym.Env):
    """11-D observations, 3-D actions, reward 1 per step, episodes of `length` steps."""

    def __init__(self, length: int = 4):
        self.observation_space = gym.spaces.Box(-10, 10, (11,), np.float32)
        self.action_space = gym.spaces.Box(-1, 1, (3,), np.float32)
        self.length = length

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        self.x = self.np_random.uniform(-1, 1, 11).astype(np.float32)
        return self.x.copy(), {}

    def step(self, action):
        self.t += 1
        self.x = (0.9 * self.x + 0.1 * np.resize(np.asarray(action, np.float32), 11)).astype(np.float32)
        return self.x.copy(), 1.0, self.t >= self.length, False, {}


def test_the_wrapper_serves_r_of_the_state_and_action(server):
    with RewardClient(prefix=server.prefix, root=server.root) as c:
        env = DarlRewardWrapper(Toy(), c)
        obs, _ = env.reset(seed=1)
        rng = np.random.default_rng(0)
        for _ in range(6):
            a = rng.uniform(-1, 1, 3).astype(np.float32)
            want, _ = c.rewards(np.asarray(obs, np.float32)[None], a[None])
            obs2, r, term, trunc, info = env.step(a)
            assert r == float(want[0]) and info["true_reward"] == 1.0
            obs = obs2
            if term or trunc:
                obs, _ = env.reset()
        with pytest.raises(RewardError, match="1-D Box"):
            DarlRewardWrapper(gym.make("CartPole-v1"), c)


def test_the_vector_wrapper_sends_one_query_per_step_and_skips_resets(server):
    with RewardClient(prefix=server.prefix, root=server.root) as c:
        venv = gym.vector.SyncVectorEnv([lambda n=n: Toy(length=2 + n) for n in range(3)])
        env = DarlRewardVecWrapper(venv, c)
        obs, _ = env.reset(seed=5)
        rng = np.random.default_rng(1)
        resetting = np.zeros(3, bool)
        saw_reset = False
        for _ in range(7):
            a = rng.uniform(-1, 1, (3, 3)).astype(np.float32)
            live = ~resetting
            # The same rows in the same batch as the wrapper's query, so the same bits
            # (a row elsewhere in a batch may differ in the last bits).
            want, _ = c.rewards(np.asarray(obs, np.float32)[live], a[live])
            obs, r, term, trunc, infos = env.step(a)
            assert r.shape == (3,)
            assert r[live].tolist() == want.astype(np.float64).tolist()
            assert (infos["true_reward"][live] == 1.0).all()
            # Next-step autoreset: those steps only reset their env.
            assert (r[~live] == 0.0).all() and (infos["true_reward"][~live] == 0.0).all()
            saw_reset |= bool((~live).any())
            resetting = np.logical_or(term, trunc)
        assert saw_reset
    stats = server.stop()
    # The wrapper's own queries: one per step (7), next to this test's 7.
    assert stats["answered"] == 14, stats


def test_halfcheetahs_z_is_shifted_into_our_convention():
    f = MUJOCO_TO_RAPIER["halfcheetah"]
    o = np.zeros((2, 17), np.float32)
    assert f(o)[:, 0].tolist() == [np.float32(0.7)] * 2 and (f(o)[:, 1:] == 0).all()
    assert (o == 0).all(), "the env's own array is left alone"
    assert MUJOCO_TO_RAPIER["hopper"] is None


def test_obs_fn_maps_the_states_the_reward_sees(server):
    shift = MUJOCO_TO_RAPIER["halfcheetah"]
    with RewardClient(prefix=server.prefix, root=server.root) as c:
        env = DarlRewardWrapper(Toy(), c, obs_fn=lambda o: o + 0.5)
        obs, _ = env.reset(seed=3)
        a = np.full(3, 0.2, np.float32)
        want, _ = c.rewards(np.asarray(obs, np.float32)[None] + 0.5, a[None])
        _, r, _, _, _ = env.step(a)
        assert r == float(want[0])
    assert shift is not None


def test_humanoids_actions_are_rescaled_into_ours():
    f = MUJOCO_ACTIONS_TO_RAPIER["humanoid"]
    a = np.array([[0.4, -0.2, 0.0]], np.float32)
    assert f(a).tolist() == [[1.0, -0.5, 0.0]]
    assert all(MUJOCO_ACTIONS_TO_RAPIER[t] is None for t in ["hopper", "walker2d", "halfcheetah", "ant"])
    assert MUJOCO_TO_RAPIER["humanoid"] is None


def test_act_fn_maps_the_actions_the_reward_sees(server):
    with RewardClient(prefix=server.prefix, root=server.root) as c:
        env = DarlRewardWrapper(Toy(), c, act_fn=lambda a: a * 2.0)
        obs, _ = env.reset(seed=4)
        a = np.full(3, 0.2, np.float32)
        want, _ = c.rewards(np.asarray(obs, np.float32)[None], (a * 2.0)[None])
        plain, _ = c.rewards(np.asarray(obs, np.float32)[None], a[None])
        _, r, _, _, _ = env.step(a)
        assert r == float(want[0])
        assert want[0] != plain[0], "the toy reward depends on the action"
