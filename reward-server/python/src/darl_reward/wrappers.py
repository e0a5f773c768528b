"""Gymnasium wrappers that train any agent on a served DARL-rs reward.

The reward of a step is ``r̂(s, a)`` of the state the action was taken in and the
action as the agent gave it (the ensemble clips actions to [-1, 1] itself, as the
env does). The env's own reward goes to ``info["true_reward"]``, so that the true
return can still be logged. ``obs_fn`` maps the env's observations ``[n, obs_dim]``
into the reward's state space where the two differ (MuJoCo's HalfCheetah: add 0.7
to ``z``, see :data:`MUJOCO_TO_RAPIER`); ``act_fn`` maps the actions ``[n, act_dim]``
the same way (MuJoCo's Humanoid: divide by its ctrlrange 0.4, see
:data:`MUJOCO_ACTIONS_TO_RAPIER`).
"""

from __future__ import annotations

from typing import Any, Callable, Dict, Optional, SupportsFloat, Tuple

import gymnasium as gym
import numpy as np

from .client import RewardClient
from .errors import RewardError


ObsFn = Callable[[np.ndarray], np.ndarray]
ActFn = Callable[[np.ndarray], np.ndarray]


def _halfcheetah_z(obs: np.ndarray) -> np.ndarray:
    out = np.array(obs, dtype=np.float32, copy=True)
    out[..., 0] += 0.7
    return out


#: ``obs_fn`` for Gymnasium's MuJoCo robots, by task: only HalfCheetah's layout
#: differs (its ``z`` is the rootz displacement from 0.7 there, the torso height in
#: ours; results/cross-engine/).
MUJOCO_TO_RAPIER: Dict[str, Optional[ObsFn]] = {
    "hopper": None,
    "walker2d": None,
    "halfcheetah": _halfcheetah_z,
    "ant": None,
    "humanoid": None,
}


def _humanoid_actions(act: np.ndarray) -> np.ndarray:
    return np.asarray(act, dtype=np.float32) / np.float32(0.4)


#: ``act_fn`` for Gymnasium's MuJoCo robots, by task: DARL-rs's actions live in
#: [-1, 1] for every robot, so the Humanoid's (MuJoCo's ctrl, in [-0.4, 0.4]) are
#: divided by 0.4 (sim/docs/humanoid-v4.md §7).
MUJOCO_ACTIONS_TO_RAPIER: Dict[str, Optional[ActFn]] = {
    "hopper": None,
    "walker2d": None,
    "halfcheetah": None,
    "ant": None,
    "humanoid": _humanoid_actions,
}


def _mapped(x: np.ndarray, fn: Optional[Callable[[np.ndarray], np.ndarray]]) -> np.ndarray:
    return x if fn is None else np.asarray(fn(x), dtype=np.float32)


def _dims(space: gym.Space, what: str) -> int:
    if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
        raise RewardError(f"the {what} space must be a 1-D Box, not {space}")
    return int(space.shape[0])


class DarlRewardWrapper(gym.Wrapper):
    """Replaces a ``gymnasium.Env``'s reward by the served ``r̂(s, a)``: one query
    per step. ``info["true_reward"]`` keeps the env's reward."""

    def __init__(
        self,
        env: gym.Env,
        client: RewardClient,
        obs_fn: Optional[ObsFn] = None,
        act_fn: Optional[ActFn] = None,
    ):
        super().__init__(env)
        self.client = client
        self.obs_fn = obs_fn
        self.act_fn = act_fn
        self.obs_dim = _dims(env.observation_space, "observation")
        self.act_dim = _dims(env.action_space, "action")
        self._obs: Optional[np.ndarray] = None

    def _state(self, obs: Any) -> np.ndarray:
        o = np.asarray(obs, dtype=np.float32).reshape(1, self.obs_dim)
        return _mapped(o, self.obs_fn)

    def reset(self, **kwargs: Any) -> Tuple[Any, Dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._obs = self._state(obs)
        return obs, info

    def step(self, action: Any) -> Tuple[Any, SupportsFloat, bool, bool, Dict[str, Any]]:
        if self._obs is None:
            raise RewardError("step() before reset()")
        a = np.asarray(action, dtype=np.float32).reshape(1, self.act_dim)
        rewards, _ = self.client.rewards(self._obs, _mapped(a, self.act_fn))
        obs, true_reward, terminated, truncated, info = self.env.step(action)
        self._obs = self._state(obs)
        info = dict(info)
        info["true_reward"] = true_reward
        return obs, float(rewards[0]), terminated, truncated, info


class DarlRewardVecWrapper(gym.vector.VectorWrapper):
    """Replaces a ``gymnasium.vector.VectorEnv``'s rewards by the served ones, with
    one batched query per step for all its envs (like imitation's
    ``RewardVecEnvWrapper``). ``infos["true_reward"]`` keeps the envs' rewards.

    Under Gymnasium's default next-step autoreset, an env whose episode ended on the
    previous step is reset by this step and its action ignored: its reward is 0, as
    the env's own, and its pair is not sent.
    """

    def __init__(
        self,
        env: gym.vector.VectorEnv,
        client: RewardClient,
        obs_fn: Optional[ObsFn] = None,
        act_fn: Optional[ActFn] = None,
    ):
        super().__init__(env)
        self.client = client
        self.obs_fn = obs_fn
        self.act_fn = act_fn
        self.obs_dim = _dims(env.single_observation_space, "observation")
        self.act_dim = _dims(env.single_action_space, "action")
        mode = env.metadata.get("autoreset_mode", gym.vector.AutoresetMode.NEXT_STEP)
        if mode != gym.vector.AutoresetMode.NEXT_STEP:
            raise RewardError(
                f"autoreset mode {mode} is not supported: use the default NEXT_STEP"
            )
        self._obs: Optional[np.ndarray] = None
        self._resetting = np.zeros(env.num_envs, dtype=bool)

    def _states(self, obs: Any) -> np.ndarray:
        o = np.asarray(obs, dtype=np.float32).reshape(self.num_envs, self.obs_dim)
        return _mapped(o, self.obs_fn)

    def reset(self, **kwargs: Any) -> Tuple[Any, Dict[str, Any]]:
        # Read before resetting: Gymnasium's vector envs pop it from the options.
        mask = (kwargs.get("options") or {}).get("reset_mask")
        obs, info = self.env.reset(**kwargs)
        states = self._states(obs)
        if mask is None or self._obs is None:
            self._obs = states
            self._resetting[:] = False
        else:
            # A partial reset: only the masked envs start afresh.
            m = np.asarray(mask, dtype=bool)
            self._obs[m] = states[m]
            self._resetting[m] = False
        return obs, info

    def step(self, actions: Any) -> Tuple[Any, Any, Any, Any, Dict[str, Any]]:
        if self._obs is None:
            raise RewardError("step() before reset()")
        acts = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, self.act_dim)
        live = ~self._resetting
        served = np.zeros(self.num_envs, dtype=np.float32)
        if live.any():
            r, _ = self.client.rewards(self._obs[live], _mapped(acts[live], self.act_fn))
            served[live] = r
        obs, true_rewards, terminations, truncations, infos = self.env.step(actions)
        self._obs = self._states(obs)
        self._resetting = np.logical_or(terminations, truncations)
        infos = dict(infos)
        infos["true_reward"] = np.asarray(true_rewards)
        return obs, served.astype(np.float64), terminations, truncations, infos
