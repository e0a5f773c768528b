"""The `darl-reward` command: query a reward server with deterministic pairs and print
one JSON line (``{"rewards": [...], "members": m, "ensemble_hash": h}``)::

    darl-reward --prefix p1 --root /tmp/p1iox --pairs 4 --seed 0
    darl-reward --connect tcp/10.0.0.1:7448 --credentials secret --pairs 4   # over zenoh

With ``--connect`` the query goes to a ``darl-reward-gateway serve`` on another machine
(`RemoteRewardClient`, the ``[remote]`` extra), with the run's ``user:password`` file.

Exit codes: 0 answered, 1 a client or bus error, 2 refused (the reason on stderr),
3 no answer in time.
"""

from __future__ import annotations

import argparse
import array
import json
import math
import sys
from typing import List, Optional, Tuple

from .client import SERVICE, RewardClient
from .errors import RewardError, RewardRefused, RewardTimeout


def deterministic_pairs(n: int, obs_dim: int, act_dim: int, seed: int) -> Tuple[List[float], List[float]]:
    """The CLI's pairs (flat): ``obs[i] = sin((i*13 + seed) * 0.07)``, ``act[i] =
    cos((i*5 + seed) * 0.11)``, computed in float64 and then rounded to float32
    (the Rust test reproduces them bit for bit)."""
    obs = array.array("f", (math.sin((i * 13 + seed) * 0.07) for i in range(n * obs_dim)))
    act = array.array("f", (math.cos((i * 5 + seed) * 0.11) for i in range(n * act_dim)))
    return obs.tolist(), act.tolist()


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(
        prog="darl-reward",
        description="Query a DARL-rs reward server with deterministic pairs; "
        'prints {"rewards": [...], "members": m, "ensemble_hash": h}.'
    )
    p.add_argument("--service", default=SERVICE)
    p.add_argument("--prefix", help="bus prefix of the server (with --root)")
    p.add_argument("--root", help="bus root folder of the server (with --prefix)")
    p.add_argument("--connect", help="zenoh endpoint of a darl-reward-gateway (tcp/host:port)")
    p.add_argument("--credentials", help="user:password file of the gateway (with --connect)")
    p.add_argument("--obs-dim", type=int, default=11)
    p.add_argument("--act-dim", type=int, default=3)
    p.add_argument("--pairs", type=int, default=4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--timeout", type=float, default=5.0, help="seconds")
    p.add_argument("--per-member", action="store_true", help="also print each member's output")
    a = p.parse_args(argv)
    if (a.prefix is None) != (a.root is None):
        p.error("--prefix and --root go together")
    if (a.connect is None) != (a.credentials is None):
        p.error("--connect and --credentials go together")
    if a.connect is not None and a.prefix is not None:
        p.error("--connect queries another machine: leave out --prefix and --root")
    if a.connect is not None and a.per_member:
        p.error("--per-member is not served over --connect")
    obs, act = deterministic_pairs(a.pairs, a.obs_dim, a.act_dim, a.seed)
    try:
        if a.connect is not None:
            from .remote import RemoteRewardClient

            with RemoteRewardClient(a.connect, a.credentials, a.service, a.timeout) as r:
                rewards, reply = r.rewards(obs, act, a.obs_dim, a.act_dim)
        else:
            with RewardClient(a.service, a.prefix, a.root, a.timeout) as c:
                rewards, reply = c.rewards(obs, act, a.obs_dim, a.act_dim, per_member=a.per_member)
    except RewardRefused as e:
        print(f"darl-reward: error: {e}", file=sys.stderr)
        return 2
    except RewardTimeout as e:
        print(f"darl-reward: error: {e}", file=sys.stderr)
        return 3
    except RewardError as e:
        print(f"darl-reward: error: {e}", file=sys.stderr)
        return 1
    out = {"rewards": list(rewards), "members": reply.members, "ensemble_hash": reply.ensemble_hash}
    if a.per_member:
        out["per_member"] = list(reply.per_member)
    print(json.dumps(out))
    return 0

