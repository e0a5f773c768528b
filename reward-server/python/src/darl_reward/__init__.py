"""darl_reward: a DARL-rs reward served by `darl serve`, for any Python agent.

- :class:`RewardClient`: batched reward queries over iceoryx2 shared memory.
- :class:`DarlRewardWrapper`: a ``gymnasium.Wrapper`` whose reward is the served one
  (the env's own in ``info["true_reward"]``).
- :class:`DarlRewardVecWrapper`: the same for a ``gymnasium.vector.VectorEnv``, one
  batched query per step across its envs.
- Errors: :class:`RewardError`, and its :class:`RewardRefused` (``.reason``) and
  :class:`RewardTimeout`.

The wrappers need gymnasium (``pip install "darl-reward[gymnasium]"``); the client
does not.
"""

from .client import SERVICE, WIRE_VERSION, Reply, RewardClient, bus_config
from .errors import REASONS, RewardError, RewardRefused, RewardTimeout

__all__ = [
    "SERVICE",
    "WIRE_VERSION",
    "REASONS",
    "Reply",
    "RewardClient",
    "RewardError",
    "RewardRefused",
    "RewardTimeout",
    "bus_config",
    "DarlRewardWrapper",
    "DarlRewardVecWrapper",
]
__version__ = "0.1.0"


def __getattr__(name: str):
    # The wrappers import gymnasium: only when asked for.
    if name in ("DarlRewardWrapper", "DarlRewardVecWrapper"):
        from . import wrappers

        return getattr(wrappers, name)
    raise AttributeError(f"module 'darl_reward' has no attribute {name!r}")
