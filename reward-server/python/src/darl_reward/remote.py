"""Rewards from a DARL-rs reward server on another host, over zenoh.

On the server's host, ``darl-reward-gateway serve --listen tcp/<address>:<port>
--credentials <file>`` answers zenoh queries with the local ``darl serve``; from
anywhere its endpoint and the credentials reach::

    from darl_reward.remote import RemoteRewardClient

    with RemoteRewardClient("tcp/198.18.1.1:7448", credentials="secret") as client:
        rewards, reply = client.rewards(obs, act)   # obs [n, 11], act [n, 3]

The query and the answer carry the same headers and floats as the local service
(the envelope, header layouts and kinds mirror ``bridge/src/wire.rs``). Needs
``pip install "darl-reward[remote]"`` (eclipse-zenoh, the version of the Rust
crate the gateway is built with).
"""

from __future__ import annotations

import json
import os
import struct
from typing import Any, Optional, Tuple, Union

from .client import SERVICE, WIRE_VERSION, Reply, _flatten
from .errors import RewardError, RewardRefused, RewardTimeout

try:  # optional
    import numpy as _np
except ImportError:  # pragma: no cover - numpy is optional
    _np = None

#: First bytes of every bridge message (``wire::MAGIC``).
MAGIC = b"DZB1"
#: ``wire::Kind::RewardRequest`` and ``RewardResponse``.
KIND_REQUEST, KIND_RESPONSE = 6, 7
_ENVELOPE = struct.Struct("<4sB3xQQ")
_REQUEST = struct.Struct("<6IQ")
_RESPONSE = struct.Struct("<6I3Q")
STATUS_OK = 0


def key(service: str = SERVICE) -> str:
    """The zenoh key of a reward service (``bridge::reward::key``)."""
    return f"darl/serve/{service}"


def load_credentials(credentials: Union[str, os.PathLike, Tuple[str, str]]) -> Tuple[str, str]:
    """``(user, password)`` as given, or read from a ``user:password`` file."""
    if isinstance(credentials, tuple):
        return credentials
    with open(credentials, encoding="utf-8") as f:
        line = f.read().strip()
    user, sep, password = line.partition(":")
    if not sep or not user or not password or "\n" in line:
        raise RewardError(f"{credentials}: expected one line user:password")
    return user, password


class RemoteRewardClient:
    """Batched reward queries to a ``darl-reward-gateway`` over zenoh."""

    def __init__(
        self,
        connect: str,
        credentials: Union[str, os.PathLike, Tuple[str, str]],
        service: str = SERVICE,
        timeout: float = 10.0,
    ):
        try:
            import zenoh
        except ImportError as e:  # pragma: no cover - depends on the extra
            raise RewardError('RemoteRewardClient needs `pip install "darl-reward[remote]"`') from e
        user, password = load_credentials(credentials)
        conf = zenoh.Config()
        for k, v in [
            ("mode", "peer"),
            ("connect/endpoints", [connect]),
            ("listen/endpoints", []),
            ("scouting/multicast/enabled", False),
            ("transport/auth/usrpwd/user", user),
            ("transport/auth/usrpwd/password", password),
        ]:
            conf.insert_json5(k, json.dumps(v))
        self._session = zenoh.open(conf)
        self._key = key(service)
        self.timeout = timeout
        self._next_id = 1

    def close(self) -> None:
        """Closes the zenoh session."""
        self._session.close()

    def __enter__(self) -> "RemoteRewardClient":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def rewards(
        self,
        obs: Any,
        act: Any,
        obs_dim: Optional[int] = None,
        act_dim: Optional[int] = None,
    ) -> Tuple[Any, Reply]:
        """Rewards of the pairs, as :meth:`darl_reward.RewardClient.rewards` returns them."""
        as_numpy = _np is not None and isinstance(obs, _np.ndarray)
        o, n, od = _flatten(obs, obs_dim, "obs")
        a, na, ad = _flatten(act, act_dim, "act")
        if na != n:
            raise RewardError(f"{n} observations but {na} actions")
        rid = self._next_id
        self._next_id += 1
        # f32 in the host's order, which is the wire's little-endian on every host we run.
        body = _REQUEST.pack(WIRE_VERSION, od, ad, n, 0, 0, rid) + o.tobytes() + a.tobytes()
        query = _ENVELOPE.pack(MAGIC, KIND_REQUEST, 0, rid) + body
        for reply in self._session.get(self._key, payload=query, timeout=self.timeout):
            if reply.ok is None:
                raise RewardError(f"the gateway answered with an error: {reply.err.payload.to_string()}")
            data = bytes(reply.ok.payload.to_bytes())
            return self._parse(data, rid, n, as_numpy)
        raise RewardTimeout(
            f"no answer from {self._key} within {self.timeout} s: is the gateway up and are the credentials right?"
        )

    @staticmethod
    def _parse(data: bytes, rid: int, n: int, as_numpy: bool) -> Tuple[Any, Reply]:
        if len(data) < _ENVELOPE.size + _RESPONSE.size:
            raise RewardError(f"a {len(data)}-byte answer is shorter than its header")
        magic, kind, _, _ = _ENVELOPE.unpack_from(data)
        if magic != MAGIC or kind != KIND_RESPONSE:
            raise RewardError(f"not a reward answer (magic {magic!r}, kind {kind})")
        _, status, reason, members, count, _, request_id, ensemble_hash, server_us = _RESPONSE.unpack_from(
            data, _ENVELOPE.size
        )
        if status != STATUS_OK:
            raise RewardRefused(reason)
        floats = data[_ENVELOPE.size + _RESPONSE.size :]
        if request_id != rid or count != n or len(floats) < 4 * n:
            raise RewardError(f"answer {request_id} ({len(floats) // 4} floats) for request {rid} of {n} pairs")
        if as_numpy:
            rewards = _np.frombuffer(floats[: 4 * n], dtype="<f4").copy()
        else:
            rewards = list(struct.unpack(f"<{n}f", floats[: 4 * n]))
        return rewards, Reply(
            ensemble_hash=ensemble_hash, members=members, server_us=server_us, request_id=request_id
        )
