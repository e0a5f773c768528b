"""The served reward for Stable-Baselines3, over SB3's own vector envs (``DummyVecEnv``,
``SubprocVecEnv``): :class:`DarlRewardSb3VecWrapper`, one batched query per step for
all envs (any algorithm), and :class:`DarlRewardRollout`, one query per rollout (PPO,
A2C: much faster with a large ensemble). Needs stable-baselines3 (``pip install
"darl-reward[sb3]"``; it brings PyTorch).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, List, Optional

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from .client import RewardClient
from .errors import RewardError
from .wrappers import ActFn, ObsFn, _mapped

if TYPE_CHECKING:
    from stable_baselines3.common.callbacks import BaseCallback


class _Pairs(VecEnvWrapper):
    """What both wrappers share: each env's state (through ``obs_fn``) before the
    step, and the actions given to it (through ``act_fn``)."""

    def __init__(
        self,
        venv: VecEnv,
        client: Optional[RewardClient],
        obs_fn: Optional[ObsFn],
        act_fn: Optional[ActFn] = None,
    ):
        super().__init__(venv)
        self.client = client
        self.obs_fn = obs_fn
        self.act_fn = act_fn
        shape = venv.observation_space.shape
        if shape is None or len(shape) != 1:
            raise RewardError(f"the observation space must be a 1-D Box, not {venv.observation_space}")
        self.obs_dim = int(shape[0])
        self._obs: Optional[np.ndarray] = None
        self._actions: Optional[np.ndarray] = None

    def _states(self, obs: Any) -> np.ndarray:
        o = np.asarray(obs, dtype=np.float32).reshape(self.num_envs, self.obs_dim)
        return _mapped(o, self.obs_fn)

    def reset(self) -> Any:
        obs = self.venv.reset()
        self._obs = self._states(obs)
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        a = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, -1)
        self._actions = _mapped(a, self.act_fn)
        self.venv.step_async(actions)


class DarlRewardSb3VecWrapper(_Pairs):
    """Replaces an SB3 ``VecEnv``'s rewards by the served ``r̂(s, a)`` of each env's
    state before the step and its action; ``info["true_reward"]`` keeps the env's
    reward and ``info["learned_reward"]`` the served one (the agent may see it
    normalized further up). SB3 resets a finished env within the same step, so every step has a
    pair: the state before it is known, even when the episode ends there."""

    def __init__(
        self,
        venv: VecEnv,
        client: RewardClient,
        obs_fn: Optional[ObsFn] = None,
        act_fn: Optional[ActFn] = None,
    ):
        super().__init__(venv, client, obs_fn, act_fn)
        self.client: RewardClient = client

    def step_wait(self) -> Any:
        if self._obs is None or self._actions is None:
            raise RewardError("step() before reset()")
        served, _ = self.client.rewards(self._obs, self._actions)
        obs, true_rewards, dones, infos = self.venv.step_wait()
        self._obs = self._states(obs)
        out: List[dict] = []
        for info, r, rhat in zip(infos, true_rewards, served):
            info = dict(info)
            info["true_reward"] = float(r)
            info["learned_reward"] = float(rhat)
            out.append(info)
        return obs, served.astype(np.float32), dones, out


class DarlRewardRollout(_Pairs):
    """The served reward for SB3's on-policy algorithms (PPO, A2C), **one batched query
    per rollout** instead of one per step: a 100-member ensemble costs about the same
    for 8 pairs as for 2,000 (its weights are read once per query), so this is the way
    to train on it at speed.

    The wrapper records each step's state and action and hands SB3 a reward of 0; its
    :meth:`callback`, passed to ``learn()``, queries the whole rollout when SB3 ends
    it, divides the rewards by the running standard deviation of their discounted
    return (as DARL-rs's PPO does, updated once per rollout), adds them to the rollout buffer
    (which already holds SB3's bootstrap of truncated episodes) and recomputes the
    returns and advantages. Put it below any ``VecNormalize``, with
    ``norm_reward=False``. ``episodes`` collects each finished episode's length, true
    return and return under the served (unscaled) reward; ``rounds`` their sums per
    rollout, for reward consistency as DARL-rs computes it. With ``client=None`` the
    env's own reward goes through the same path (the oracle of a comparison, scaled
    exactly as the served rewards are).
    """

    def __init__(
        self,
        venv: VecEnv,
        client: Optional[RewardClient],
        obs_fn: Optional[ObsFn] = None,
        act_fn: Optional[ActFn] = None,
    ):
        super().__init__(venv, client, obs_fn, act_fn)
        n = self.num_envs
        self._pairs: List[tuple] = []  # per step: (states [n, od], actions [n, ad], true [n], dones [n])
        self.queries = 0
        #: Every finished episode: env steps when it ended, length, true and served return.
        self.episodes: List[dict] = []
        #: Per rollout, its finished episodes' sums (``consistency.rs``'s round returns):
        #: env_steps, episodes, length_sum, true_return_sum, learned_return_sum.
        self.rounds: List[dict] = []
        # The discounted return's running statistics: DARL-rs's RunningNorm (mean 0,
        # variance 1, a prior count of 1e-4), updated once per rollout.
        self._ret = np.zeros(n)
        self._ret_count, self._ret_mean, self._ret_var = 1e-4, 0.0, 1.0
        self.steps = 0
        self._clear_episodes()

    def _clear_episodes(self) -> None:
        n = self.num_envs
        self._true_sum, self._hat_sum, self._len = np.zeros(n), np.zeros(n), np.zeros(n, dtype=int)

    def reset(self) -> Any:
        obs = super().reset()
        # A reset ends every episode in progress: none is carried over into the next.
        self._clear_episodes()
        self._ret[:] = 0.0
        return obs

    def step_wait(self) -> Any:
        if self._obs is None or self._actions is None:
            raise RewardError("step() before reset()")
        obs, true_rewards, dones, infos = self.venv.step_wait()
        self._pairs.append((self._obs, self._actions, np.asarray(true_rewards, dtype=np.float64),
                            np.asarray(dones, dtype=bool)))
        self._obs = self._states(obs)
        self.steps += self.num_envs
        out = []
        for info, r in zip(infos, true_rewards):
            info = dict(info)
            info["true_reward"] = float(r)
            out.append(info)
        return obs, np.zeros(self.num_envs, dtype=np.float32), dones, out

    def _scale(self, rewards: np.ndarray, dones: np.ndarray, gamma: float) -> np.ndarray:
        """``rewards [T, n]`` over the std of the discounted return, as DARL-rs's PPO
        (``learner/src/ppo.rs``, ``RewardScaler``): the rollout's discounted returns
        first update the running statistics, then the whole rollout is divided by one
        std."""
        rets = np.empty_like(rewards)
        for t in range(rewards.shape[0]):
            self._ret = self._ret * gamma + rewards[t]
            rets[t] = self._ret
            self._ret[dones[t]] = 0.0
        n = rets.size
        bm, bv = float(rets.mean()), float(rets.var())
        delta, tot = bm - self._ret_mean, self._ret_count + n
        self._ret_mean += delta * n / tot
        m2 = self._ret_var * self._ret_count + bv * n + delta * delta * self._ret_count * n / tot
        self._ret_var, self._ret_count = m2 / tot, tot
        return rewards / np.sqrt(self._ret_var + 1e-8)

    def relabel(self, rollout_buffer: Any, last_values: Any, last_dones: Any, gamma: float) -> np.ndarray:
        """Serves the rollout recorded since the last call in one query and writes it
        into ``rollout_buffer`` (see the class); returns the served rewards ``[T, n]``."""
        if not self._pairs:
            raise RewardError("no steps recorded: is the wrapper below the algorithm's env?")
        states = np.concatenate([p[0] for p in self._pairs])
        actions = np.concatenate([p[1] for p in self._pairs])
        true = np.stack([p[2] for p in self._pairs])
        dones = np.stack([p[3] for p in self._pairs])
        self._pairs = []
        t, n = dones.shape
        if self.client is None:
            served = true.copy()
        else:
            r, _ = self.client.rewards(states, actions)
            self.queries += 1
            served = np.asarray(r, dtype=np.float64).reshape(t, n)
        if rollout_buffer.rewards.shape != (t, n):
            raise RewardError(
                f"the rollout buffer holds {rollout_buffer.rewards.shape} rewards, "
                f"the wrapper recorded {(t, n)} steps"
            )
        rollout_buffer.rewards += self._scale(served, dones, gamma).astype(rollout_buffer.rewards.dtype)
        rollout_buffer.compute_returns_and_advantage(last_values=last_values, dones=last_dones)
        first = len(self.episodes)
        for k in range(t):
            self._true_sum += true[k]
            self._hat_sum += served[k]
            self._len += 1
            for i in np.flatnonzero(dones[k]):
                self.episodes.append({"t": self.steps - (t - 1 - k) * n, "length": int(self._len[i]),
                                      "true_return": float(self._true_sum[i]),
                                      "learned_return": float(self._hat_sum[i])})
                self._true_sum[i] = self._hat_sum[i] = 0.0
                self._len[i] = 0
        done_now = self.episodes[first:]
        self.rounds.append({
            "env_steps": self.steps,
            "episodes": len(done_now),
            "length_sum": sum(e["length"] for e in done_now),
            "true_return_sum": sum(e["true_return"] for e in done_now),
            "learned_return_sum": sum(e["learned_return"] for e in done_now),
        })
        return served

    def callback(self) -> "BaseCallback":
        """The callback that relabels each rollout; pass it to ``learn()``."""
        from stable_baselines3.common.callbacks import BaseCallback

        wrapper = self

        class _Relabel(BaseCallback):
            def _on_step(self) -> bool:
                return True

            def _on_rollout_end(self) -> None:
                wrapper.relabel(self.model.rollout_buffer, self.locals["values"],
                                self.locals["dones"], self.model.gamma)

        return _Relabel()
