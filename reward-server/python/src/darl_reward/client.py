"""The client of the DARL-rs reward server (`darl serve`).

The server answers iceoryx2 request-response queries on a service (default
``darl/reward``): a request is a ``RewardRequestHeader`` user header plus an f32
slice ``obs [count, obs_dim] | act [count, act_dim]``; the response is a
``RewardResponseHeader`` plus ``rewards [count]`` (and ``per_member [count,
members]`` when asked). The wire types mirror ``protocol/src/bus/headers.rs``; keep
them in step with it (``WIRE_VERSION``).

::

    from darl_reward import RewardClient, RewardRefused

    with RewardClient(prefix="p1", root="/tmp/p1iox") as client:
        rewards, reply = client.rewards(obs, act)   # obs [n, 11], act [n, 3]
        print(rewards, reply.members, hex(reply.ensemble_hash))

``obs``/``act`` may be numpy arrays (2-D, or 1-D with ``obs_dim``/``act_dim``), lists
of rows, or flat lists with ``obs_dim``/``act_dim``. Rewards come back as a numpy
float32 array when ``obs`` was a numpy array, else as a list of floats.

Without ``prefix``/``root`` the client uses iceoryx2's default config, like a server
started without them. Needs ``iceoryx2==0.10.0``, the version of the Rust crate the
server is built with.
"""

from __future__ import annotations

import array
import ctypes
import os
import re
import time
from dataclasses import dataclass
from typing import Any, Optional, Sequence, Tuple

import iceoryx2 as iox2

from .errors import RewardError, RewardRefused, RewardTimeout

try:  # optional
    import numpy as _np
except ImportError:  # pragma: no cover - numpy is optional
    _np = None

#: Version of the header and payload layouts (``darl_protocol::bus::WIRE_VERSION``).
WIRE_VERSION = 3
#: Default service name (``darl_protocol::bus::service::REWARD``).
SERVICE = "darl/reward"
#: Suffix of the event service that wakes the server (``REWARD_EVENT_SUFFIX``).
EVENT_SUFFIX = "/event"
#: Suffix of the event service the server notifies after each batch's answers
#: (``REWARD_DONE_SUFFIX``).
DONE_SUFFIX = "/done"
#: Seconds a client spins on its answer before it blocks on the done event (a
#: spinning client of a long query takes a core from the server).
SPIN_S = 50e-6
#: Longest block between two polls (bounds the cost of a missed wake-up).
WAIT_SLICE_S = 0.002
#: ``reward_flags::PER_MEMBER``: also return each member's output.
PER_MEMBER = 1

STATUS_OK = 0
STATUS_ERROR = 1

_F32 = ctypes.sizeof(ctypes.c_float)


class RewardRequestHeader(ctypes.Structure):
    """``darl_protocol::bus::RewardRequestHeader`` (#[repr(C)], 32 bytes)."""

    _fields_ = [
        ("wire_version", ctypes.c_uint32),
        ("obs_dim", ctypes.c_uint32),
        ("act_dim", ctypes.c_uint32),
        ("count", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("reserved", ctypes.c_uint32),
        ("request_id", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        """Must equal the Rust ``#[type_name]``, or the service will not open."""
        return "darl::RewardRequestHeader"


class RewardResponseHeader(ctypes.Structure):
    """``darl_protocol::bus::RewardResponseHeader`` (#[repr(C)], 48 bytes)."""

    _fields_ = [
        ("wire_version", ctypes.c_uint32),
        ("status", ctypes.c_uint32),
        ("reason", ctypes.c_uint32),
        ("members", ctypes.c_uint32),
        ("count", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("request_id", ctypes.c_uint64),
        ("ensemble_hash", ctypes.c_uint64),
        ("server_us", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        """Must equal the Rust ``#[type_name]``, or the service will not open."""
        return "darl::RewardResponseHeader"


assert ctypes.sizeof(RewardRequestHeader) == 32
assert ctypes.sizeof(RewardResponseHeader) == 48


@dataclass(frozen=True)
class Reply:
    """What a response carried besides the rewards."""

    #: FNV-1a hash of the ensemble file that answered.
    ensemble_hash: int
    #: Ensemble members.
    members: int
    #: Server-side time, microseconds.
    server_us: int
    #: This request's id (echoed by the server).
    request_id: int
    #: Each member's output, ``[count, members]`` row-major (only with ``per_member``).
    per_member: Any = None


def bus_config(prefix: Optional[str] = None, root: Optional[str] = None):
    """The iceoryx2 config of a bus: isolated like ``darl_protocol::bus::isolated_config``
    (global prefix ``<prefix>_``, root path ``<root>/``, root created with mode 0700),
    or iceoryx2's global (default) config when both are None."""
    if prefix is None and root is None:
        return iox2.config.global_config()
    if prefix is None or root is None:
        raise RewardError("prefix and root go together (an isolated bus needs both)")
    if not re.fullmatch(r"[A-Za-z0-9_-]{1,40}", prefix):
        raise RewardError(f"prefix '{prefix}' must be 1-40 ASCII letters, digits, '_' or '-'")
    root = os.fspath(root)
    if len(root.encode()) > 100:
        raise RewardError(f"root {root} is longer than 100 bytes")
    os.makedirs(root, mode=0o700, exist_ok=True)
    try:
        os.chmod(root, 0o700)
    except OSError:
        pass
    cfg = iox2.config.default()
    # `global_cfg` is a live view: assigning its fields changes `cfg`.
    cfg.global_cfg.prefix = iox2.FileName.new(prefix + "_")
    cfg.global_cfg.root_path = iox2.Path.new(root if root.endswith("/") else root + "/")
    return cfg


def _flatten(x: Any, dim: Optional[int], what: str) -> Tuple[Any, int, int]:
    """``x`` as contiguous f32 memory: (object with the bytes, rows, dim)."""
    if _np is not None and isinstance(x, _np.ndarray):
        a = _np.ascontiguousarray(x, dtype=_np.float32)
        if a.ndim == 2:
            if dim is not None and dim != a.shape[1]:
                raise RewardError(f"{what} has {a.shape[1]} columns, {what}_dim is {dim}")
            dim = a.shape[1]
        elif a.ndim != 1 or dim is None:
            raise RewardError(f"{what} must be 2-D, or 1-D with {what}_dim")
        a = a.reshape(-1)
        flat = a
        n = a.size
    else:
        seq = list(x)
        row_types = (list, tuple) if _np is None else (list, tuple, _np.ndarray)
        if seq and isinstance(seq[0], row_types):
            width = len(seq[0])
            if dim is not None and dim != width:
                raise RewardError(f"{what} rows have {width} values, {what}_dim is {dim}")
            if any(len(r) != width for r in seq):
                raise RewardError(f"{what} rows differ in length")
            dim = width
            seq = [v for r in seq for v in r]
        elif dim is None:
            raise RewardError(f"flat {what} needs {what}_dim")
        flat = array.array("f", seq)
        n = len(flat)
    if not dim or dim <= 0 or n % dim != 0:
        raise RewardError(f"{n} {what} floats are not rows of {dim}")
    return flat, n // dim, dim


def _address(flat: Any) -> int:
    if isinstance(flat, array.array):
        return flat.buffer_info()[0]
    return flat.ctypes.data


def _floats(ptr: int, n: int, as_numpy: bool) -> Any:
    """Copies ``n`` f32s out of shared memory."""
    raw = ctypes.string_at(ptr, n * _F32) if n else b""
    if as_numpy:
        return _np.frombuffer(raw, dtype=_np.float32).copy()
    out = array.array("f")
    out.frombytes(raw)
    return out.tolist()


class RewardClient:
    """A connection to one reward service.

    ``prefix``/``root``: the bus of a server started with ``--prefix``/``--root``
    (both or neither). ``timeout``: seconds to wait for each response. After a
    timeout or an iceoryx2 error the ports are dropped and the next call reconnects
    (like the Rust ``RewardClient``).
    """

    def __init__(
        self,
        service: str = SERVICE,
        prefix: Optional[str] = None,
        root: Optional[str] = None,
        timeout: float = 5.0,
    ):
        self.service = service
        self.timeout = float(timeout)
        self._next_id = 1
        self._ports = None
        try:
            self._node = (
                iox2.NodeBuilder.new()
                .config(bus_config(prefix, root))
                # Leave SIGINT to Python (KeyboardInterrupt).
                .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
                .create(iox2.ServiceType.Ipc)
            )
        except RewardError:
            raise
        except Exception as e:  # iceoryx2 errors
            raise RewardError(f"iceoryx2 node: {e!r}") from e
        self._connect()

    # -- connection ---------------------------------------------------------
    def _connect(self) -> None:
        self._drop_ports()
        try:
            factory = (
                self._node.service_builder(iox2.ServiceName.new(self.service))
                .request_response(iox2.Slice[ctypes.c_float], iox2.Slice[ctypes.c_float])
                .request_header(RewardRequestHeader)
                .response_header(RewardResponseHeader)
                # The same QoS as darl_protocol::bus::open_reward.
                .max_servers(2)
                .max_clients(16)
                .max_active_requests_per_client(4)
                .max_response_buffer_size(4)
                .enable_safe_overflow_for_requests(False)
                .open_or_create()
            )
            client = (
                factory.client_builder()
                .initial_max_slice_len(1024)
                .allocation_strategy(iox2.AllocationStrategy.PowerOfTwo)
                .create()
            )
            event = (
                self._node.service_builder(iox2.ServiceName.new(self.service + EVENT_SUFFIX))
                .event()
                .max_notifiers(64)
                .max_listeners(4)
                .open_or_create()
            )
            notifier = event.notifier_builder().create()
        except Exception as e:
            raise RewardError(f"iceoryx2 opening '{self.service}': {e!r}") from e
        try:
            done_event = (
                self._node.service_builder(iox2.ServiceName.new(self.service + DONE_SUFFIX))
                .event()
                .max_notifiers(4)
                .max_listeners(64)
                .open_or_create()
            )
            listener = done_event.listener_builder().create()
        except Exception:
            done_event = listener = None  # every listener slot taken: poll instead
        self._ports = (factory, client, event, notifier, done_event, listener)

    def _drop_ports(self) -> None:
        ports, self._ports = self._ports, None
        if ports is None:
            return
        for p in (ports[5], ports[3], ports[1]):  # listener, notifier, client
            if p is None:
                continue
            try:
                p.delete()
            except Exception:
                pass

    def close(self) -> None:
        """Releases the ports and the node (also done by ``with``)."""
        self._drop_ports()
        self._node = None

    def __enter__(self) -> "RewardClient":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # -- queries ------------------------------------------------------------
    def rewards(
        self,
        obs: Any,
        act: Any,
        obs_dim: Optional[int] = None,
        act_dim: Optional[int] = None,
        per_member: bool = False,
    ) -> Tuple[Any, Reply]:
        """Rewards of the pairs ``obs [n, obs_dim]``, ``act [n, act_dim]``.

        Returns ``(rewards, Reply)``; ``rewards`` is a float32 numpy array when
        ``obs`` is a numpy array, else a list of floats. With ``per_member``,
        ``Reply.per_member`` holds each member's output ``[n * members]``.
        Raises ``RewardRefused`` (``.reason``: ``dims``, ``non_finite``, ...) when the
        server refuses, ``RewardTimeout`` when no answer comes in time.
        """
        as_numpy = _np is not None and isinstance(obs, _np.ndarray)
        o, n, od = _flatten(obs, obs_dim, "obs")
        a, na, ad = _flatten(act, act_dim, "act")
        if na != n:
            raise RewardError(f"{n} observations but {na} actions")
        rid = self._next_id
        self._next_id += 1
        header = RewardRequestHeader(
            wire_version=WIRE_VERSION,
            obs_dim=od,
            act_dim=ad,
            count=n,
            flags=PER_MEMBER if per_member else 0,
            reserved=0,
            request_id=rid,
        )
        h, body = self._exchange(header, [(o, n * od), (a, n * ad)], as_numpy)
        if h.status != STATUS_OK:
            raise RewardRefused(h.reason)
        m = h.members
        if h.request_id != rid or h.count != n or len(body) < n:
            raise RewardError(
                f"response {h.request_id} for {n} pairs of request {rid} ({len(body)} floats)"
            )
        pm = body[n : n + n * m] if per_member else None
        reply = Reply(h.ensemble_hash, m, h.server_us, h.request_id, pm)
        return body[:n], reply

    def raw(self, header: RewardRequestHeader, payload: Sequence[float]):
        """Sends any header and payload (tests of the server's checks); returns the
        response header and payload floats without interpreting the status."""
        flat = array.array("f", payload)
        return self._exchange(header, [(flat, len(flat))], False)

    def _exchange(self, header: RewardRequestHeader, parts, as_numpy: bool):
        if self._node is None:
            raise RewardError("the client is closed")
        if self._ports is None:
            self._connect()
        _, client, _, notifier, _, listener = self._ports
        total = sum(k for _, k in parts)
        try:
            req = client.loan_slice_uninit(total)
            dst = req.payload().as_ptr()
            for flat, k in parts:
                if k:
                    ctypes.memmove(dst, _address(flat), k * _F32)
                dst += k * _F32
            ctypes.memmove(req.user_header_ptr, ctypes.byref(header), ctypes.sizeof(header))
            pending = req.assume_init().send()
        except Exception as e:
            self._drop_ports()
            raise RewardError(f"iceoryx2 send: {e!r}") from e
        try:
            notifier.notify()
        except Exception:
            pass  # the server also polls every 2 ms
        t0 = time.monotonic()
        failure: Optional[RewardError] = None
        h = body = None
        try:
            while True:
                try:
                    resp = pending.receive()
                except Exception as e:
                    failure = RewardError(f"iceoryx2 receive: {e!r}")
                    break
                if resp is not None:
                    try:
                        h = RewardResponseHeader.from_buffer_copy(
                            bytes(resp.user_header().contents)
                        )
                        # In Python `Slice.len()` counts bytes; the iceoryx2 header
                        # counts elements.
                        n = resp.header.number_of_elements
                        body = _floats(resp.payload().as_ptr(), n, as_numpy)
                    finally:
                        resp.delete()
                    break
                waited = time.monotonic() - t0
                if waited > self.timeout:
                    failure = RewardTimeout(
                        f"no response from reward service '{self.service}' within "
                        f"{self.timeout * 1000:.0f} ms (is `darl serve` running on the "
                        "same --prefix/--root?)"
                    )
                    break
                if waited < SPIN_S:
                    continue
                slice_s = min(WAIT_SLICE_S, self.timeout - waited)
                if listener is not None:
                    # Any batch's wake-up (other clients' too) sends it back to the check.
                    try:
                        listener.timed_wait(iox2.Duration.from_secs_f64(slice_s))
                    except Exception:
                        time.sleep(0.0001)
                else:
                    time.sleep(min(slice_s, 0.0001))
        finally:
            try:
                pending.delete()
            except Exception:
                pass
        if failure is not None:
            # Server gone or restarting: drop the ports, reconnect next time.
            self._drop_ports()
            raise failure
        return h, body
