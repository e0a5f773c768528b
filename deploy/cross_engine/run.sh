#!/usr/bin/env bash
# The rapier-to-MuJoCo checks, in a throwaway venv outside the project ($VENV, made
# here from PyPI: gymnasium[mujoco] 1.x, matplotlib). Today: the observation-layout
# check (layout_check.py) into results/cross-engine/.
# Usage: deploy/cross_engine/run.sh [path/to/darl]
set -euo pipefail
DARL=${1:-target/release/darl}
VENV=${VENV:-/tmp/darl-mujoco-venv}
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c "import gymnasium, mujoco, matplotlib" 2>/dev/null; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q --disable-pip-version-check "gymnasium[mujoco]==1.*" matplotlib
fi
"$VENV/bin/python" deploy/cross_engine/layout_check.py --darl "$DARL" --out results/cross-engine
