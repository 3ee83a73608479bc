"""MAVProxy (an independent ground station) against our vehicle: connect, list waypoints."""

from __future__ import annotations

import os
import queue
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pytest

from tests.interop.conftest import free_udp_port, running_sim

pytestmark = pytest.mark.interop
MAVPROXY = Path(sys.executable).with_name("mavproxy.py")
WP_RE = re.compile(
    r"(\d+) (\d+) (-?\d+\.\d+) (-?\d+\.\d+) (-?\d+\.\d+) p1=(\S+) p2=\S+ p3=\S+ p4=\S+ cur=(\d) auto=(\d)"
)

if not MAVPROXY.exists():
    pytest.skip("MAVProxy is not installed (make test installs it)", allow_module_level=True)


class MAVProxy:
    def __init__(self, args: list[str]) -> None:
        self.home = tempfile.mkdtemp(prefix="mavproxy-home-")
        env = dict(os.environ, HOME=self.home, PYTHONUNBUFFERED="1")
        env.pop("DISPLAY", None)
        self.p = subprocess.Popen(
            [sys.executable, "-u", str(MAVPROXY), *args],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            bufsize=1,
            cwd=self.home,
            env=env,
        )
        self.lines: list[str] = []
        self.q: queue.Queue[str] = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.p.stdout is not None
        for line in self.p.stdout:
            self.lines.append(line.rstrip("\n"))
            self.q.put(self.lines[-1])

    def send(self, cmd: str) -> None:
        assert self.p.stdin is not None
        self.p.stdin.write(cmd + "\n")
        self.p.stdin.flush()

    def expect(
        self, rx: re.Pattern[str] | str, timeout: float = 10.0, count: int = 1
    ) -> list[re.Match[str]]:
        pattern = re.compile(rx) if isinstance(rx, str) else rx
        found: list[re.Match[str]] = []
        deadline = time.monotonic() + timeout
        while len(found) < count:
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(
                    f"timeout waiting for {pattern.pattern!r}:\n" + "\n".join(self.lines[-40:])
                )
            try:
                line = self.q.get(timeout=left)
            except queue.Empty:
                continue
            m = pattern.search(line)
            if m:
                found.append(m)
        return found

    def close(self) -> int:
        if self.p.stdin:
            self.p.stdin.close()
        try:
            rc = self.p.wait(10)
        except subprocess.TimeoutExpired:
            self.p.kill()
            rc = self.p.wait()
        shutil.rmtree(self.home, ignore_errors=True)
        return rc


def test_mavproxy_connects_and_lists_the_waypoints():
    port = free_udp_port()
    mp = MAVProxy(
        [
            f"--master=udpin:127.0.0.1:{port}",
            "--no-state",
            "--default-modules=wp",
            "--streamrate=-1",
        ]
    )
    try:
        mp.expect("Waiting for heartbeat", 30)
        with running_sim(f"udpout:127.0.0.1:{port}", mission="survey") as run:
            mp.expect(r"online system 1", 15)
            expected = run.sim.engine.mission.to_items()
            mp.send("wp list")
            rows = mp.expect(WP_RE, 20, count=len(expected))
            mp.send("status GLOBAL_POSITION_INT")
            pos = mp.expect(r"GLOBAL_POSITION_INT \{.*relative_alt : (-?\d+)", 10)[0]
    finally:
        rc = mp.close()
    assert rc in (0, 1)  # MAVProxy exits with sys.exit(1) after unloading its modules
    for m, want in zip(rows, expected, strict=True):
        assert int(m[1]) == want.command and int(m[2]) == want.frame
        assert float(m[3]) == pytest.approx(want.x / 1e7, abs=1e-7)
        assert float(m[4]) == pytest.approx(want.y / 1e7, abs=1e-7)
        assert float(m[6]) == pytest.approx(want.param1, abs=1e-6)
    assert int(pos[1]) == pytest.approx(
        40_000, abs=500
    )  # the survey flies at 40 m (mm on the wire)
