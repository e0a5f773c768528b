#!/usr/bin/env bash
# Decodes a recording with the standard Python MCAP readers (mcap, mcap-ros2-support),
# in a throwaway venv: proof that run.mcap needs nothing of ours to be read.
# Usage: deploy/check/mcap_python.sh runs/<run>/run.mcap
set -euo pipefail
file=${1:?usage: $0 <run.mcap>}
venv=${VENV:-/tmp/darl-mcap-venv}
[ -x "$venv/bin/python" ] || { python3 -m venv "$venv" && "$venv/bin/pip" install -q mcap mcap-ros2-support; }
"$venv/bin/python" - "$file" <<'PY'
import json, sys
from mcap.reader import make_reader
from mcap_ros2.reader import read_ros2_messages
path = sys.argv[1]
chunks = [m.ros_msg for m in read_ros2_messages(path, topics=["/darl/trajectory"])]
if not chunks:
    digests = sum(1 for _ in read_ros2_messages(path, topics=["/darl/trajectory/digest"]))
    sys.exit(f"{path}: no trajectory chunks with floats" + (
        f" ({digests} digests: recorded with --payloads digest)" if digests else ""))
policies = [m.ros_msg.policy_version for m in read_ros2_messages(path, topics=["/darl/policy"])]
with open(path, "rb") as f:
    r = make_reader(f)
    metrics = [json.loads(m.data) for _, _, m in r.iter_messages(topics=["/darl/metrics"])]
    config = {md.name: dict(md.metadata) for md in r.iter_metadata()}
c = chunks[0]
assert len(c.obs) == c.steps * c.env_count * c.obs_dim, "obs length"
print(json.dumps({
    "chunks": len(chunks), "policies": policies, "metric_rounds": [m["iteration"] for m in metrics],
    "first_chunk": {"actor": c.actor_id, "policy_version": c.policy_version, "steps": c.steps,
                    "envs": c.env_count, "mean_reward": sum(c.reward) / len(c.reward)},
    "config_keys": sorted(config.get("config", {})),
}))
PY
