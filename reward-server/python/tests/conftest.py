"""A real reward server for the tests: `darl serve` (the binary named by $DARL_BIN) on
an isolated bus of its own, with a synthetic 3-member Hopper ensemble."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import tempfile
import time
import uuid
from pathlib import Path
from typing import Iterator, List, Optional

import pytest


def darl_bin() -> str:
    path = os.environ.get("DARL_BIN")
    if not path or not Path(path).exists():
        pytest.fail("set DARL_BIN to a built darl binary (cargo build --release: target/release/darl)")
    return path


class Server:
    """`darl serve` on its own bus; restartable."""

    def __init__(self, root: Path, extra: List[str]):
        self.dir = root
        self.prefix = "py" + uuid.uuid4().hex[:10]
        self.root = str(root / "iox")
        self.ensemble = root / "synth.ensemble"
        self.extra = extra
        self.proc: Optional[subprocess.Popen] = None
        out = subprocess.run(
            [darl_bin(), "ensemble", "synth", "--task", "hopper", "--members", "3",
             "--seed", "7", "--out", str(self.ensemble)],
            capture_output=True, text=True, check=True,
        )
        self.info = json.loads(out.stdout.strip().splitlines()[-1])

    def start(self) -> None:
        ready = self.dir / "ready"
        ready.unlink(missing_ok=True)
        self.proc = subprocess.Popen(
            [darl_bin(), "serve", "--ensemble", str(self.ensemble), "--prefix", self.prefix,
             "--root", self.root, "--ready-file", str(ready), *self.extra],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )
        t0 = time.monotonic()
        while not ready.exists():
            if self.proc.poll() is not None:
                raise RuntimeError(f"darl serve exited: {self.proc.stderr.read()}")
            if time.monotonic() - t0 > 30:
                raise RuntimeError("darl serve not ready in 30 s")
            time.sleep(0.01)

    def stop(self) -> dict:
        """Stops it (SIGINT) and returns its stats line."""
        assert self.proc is not None
        self.proc.send_signal(signal.SIGINT)
        out, err = self.proc.communicate(timeout=10)
        self.proc = None
        return json.loads(out.strip().splitlines()[-1])


@pytest.fixture
def server() -> Iterator[Server]:
    with tempfile.TemporaryDirectory(prefix="darl-py-") as d:
        s = Server(Path(d), ["--max-pairs", "64"])
        s.start()
        try:
            yield s
        finally:
            if s.proc is not None:
                s.proc.kill()
                s.proc.wait()
