"""The client against a real server: answers, every refusal reason, reconnection."""

from __future__ import annotations

import math

import numpy as np
import pytest

from darl_reward import (
    REASONS,
    WIRE_VERSION,
    RewardClient,
    RewardError,
    RewardRefused,
    RewardTimeout,
)
from darl_reward.client import RewardRequestHeader
from darl_reward.cli import deterministic_pairs, main


def pairs(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-1, 1, (n, 11)).astype(np.float32),
            rng.uniform(-1, 1, (n, 3)).astype(np.float32))


def test_numpy_and_lists_get_the_same_rewards(server):
    obs, act = pairs(7)
    with RewardClient(prefix=server.prefix, root=server.root) as c:
        r_np, reply = c.rewards(obs, act)
        r_list, _ = c.rewards(obs.tolist(), act.tolist())
        r_flat, _ = c.rewards(obs.reshape(-1).tolist(), act.reshape(-1).tolist(), 11, 3)
        r_pm, pm = c.rewards(obs, act, per_member=True)
    assert isinstance(r_np, np.ndarray) and r_np.dtype == np.float32 and r_np.shape == (7,)
    assert r_np.tolist() == r_list == r_flat == r_pm.tolist()
    assert reply.members == 3 and reply.ensemble_hash != 0
    assert len(pm.per_member) == 7 * 3
    # Different pairs, different rewards: the answer depends on the input.
    assert len(set(r_list)) > 1


def raw(c: RewardClient, *, wire=WIRE_VERSION, obs_dim=11, act_dim=3, count=2, payload=None):
    header = RewardRequestHeader(wire_version=wire, obs_dim=obs_dim, act_dim=act_dim,
                                 count=count, flags=0, reserved=0, request_id=99)
    if payload is None:
        payload = [0.1] * (count * (obs_dim + act_dim))
    h, _ = c.raw(header, payload)
    return REASONS[h.reason]


def test_every_refusal_reason_comes_back_by_name(server):
    obs, act = pairs(2)
    with RewardClient(prefix=server.prefix, root=server.root) as c:
        with pytest.raises(RewardRefused) as e:
            c.rewards(obs[:, :5], act)
        assert e.value.reason == "dims" and "obs_dim or act_dim" in str(e.value)
        bad = obs.copy()
        bad[1, 4] = math.nan
        with pytest.raises(RewardRefused) as e:
            c.rewards(bad, act)
        assert e.value.reason == "non_finite"
        big_obs, big_act = pairs(65)
        with pytest.raises(RewardRefused) as e:
            c.rewards(big_obs, big_act)
        assert e.value.reason == "too_many"
        assert raw(c, wire=WIRE_VERSION + 1) == "wire_version"
        assert raw(c, count=0, payload=[]) == "empty"
        assert raw(c, count=3, payload=[0.1] * 14) == "payload_length"
        # Refusals leave the connection usable.
        r, _ = c.rewards(obs, act)
        assert len(r) == 2
    stats = server.stop()
    for reason in ["dims", "non_finite", "too_many", "wire_version", "empty", "payload_length"]:
        assert stats["refused"][reason] == 1, stats
    assert stats["answered"] == 1, stats


def test_bad_input_is_refused_before_it_is_sent(server):
    with RewardClient(prefix=server.prefix, root=server.root) as c:
        with pytest.raises(RewardError, match="observations but"):
            c.rewards(np.zeros((3, 11), np.float32), np.zeros((2, 3), np.float32))
        with pytest.raises(RewardError, match="needs obs_dim"):
            c.rewards([0.0] * 11, [0.0] * 3)
    with pytest.raises(RewardError, match="go together"):
        RewardClient(prefix=server.prefix)


def test_the_client_reconnects_after_a_server_restart(server):
    obs, act = pairs(4, seed=3)
    with RewardClient(prefix=server.prefix, root=server.root, timeout=0.5) as c:
        before, _ = c.rewards(obs, act)
        server.stop()
        with pytest.raises(RewardTimeout, match="no response"):
            c.rewards(obs, act)
        server.start()
        after, _ = c.rewards(obs, act)
    assert after.tolist() == before.tolist()


def test_the_command_prints_one_json_line(server, capsys):
    code = main(["--prefix", server.prefix, "--root", server.root, "--pairs", "3", "--seed", "2"])
    out = capsys.readouterr().out.strip().splitlines()[-1]
    import json

    got = json.loads(out)
    assert code == 0 and len(got["rewards"]) == 3 and got["members"] == 3
    obs, act = deterministic_pairs(3, 11, 3, 2)
    with RewardClient(prefix=server.prefix, root=server.root) as c:
        want, _ = c.rewards(obs, act, 11, 3)
    assert got["rewards"] == want
    assert main(["--prefix", server.prefix, "--root", server.root, "--obs-dim", "5"]) == 2


@pytest.mark.parametrize(
    "argv, reason",
    [
        (["--connect", "tcp/127.0.0.1:7448"], "--connect and --credentials go together"),
        (["--credentials", "secret"], "--connect and --credentials go together"),
        (
            ["--connect", "tcp/127.0.0.1:7448", "--credentials", "s", "--prefix", "p", "--root", "r"],
            "leave out --prefix and --root",
        ),
        (["--connect", "tcp/127.0.0.1:7448", "--credentials", "s", "--per-member"], "--per-member"),
    ],
)
def test_the_command_refuses_mixed_local_and_remote_options(argv, reason, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    assert reason in capsys.readouterr().err
