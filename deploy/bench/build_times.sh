#!/usr/bin/env bash
# Issue 15's build figures: fresh clones of HEAD, one after the other. Run it on an
# idle machine (pause experiments first); prints one line per step.
#   deploy/bench/build_times.sh [repo]   (default: this checkout)
set -euo pipefail
repo=${1:-$(cd "$(dirname "$0")/../.." && pwd)}
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
git clone -q "$repo" "$t/one" && cd "$t/one"
echo "commit $(git log --oneline -1)"
/usr/bin/time -f "build: %e s wall, %U s user" cargo build --release --locked --timings 2>&1 | tail -1
/usr/bin/time -f "demo: %e s wall" cargo run --release -- demo 2>&1 | tail -1
/usr/bin/time -f "test: %e s wall" cargo test --release --workspace --locked 2>&1 | tail -1
git clone -q "$repo" "$t/two" && cd "$t/two"
/usr/bin/time -f "ci: %e s wall" .ci/run 2>&1 | grep -E "^ci"
