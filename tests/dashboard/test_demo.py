"""`uav-energy demo` end to end, as CI and `make demo </dev/null` run it: no terminal, so
headless, a bounded time, a summary on stdout, exit 0."""

from __future__ import annotations

import re
import subprocess
import sys
import time

import pytest

from tests.cli_guard import run_process


def test_demo_without_a_terminal_runs_headless_and_prints_the_summary():
    t = time.monotonic()
    proc = run_process(
        [sys.executable, "-m", "uav_energy", "demo", "--duration", "3"],
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=60,
    )
    wall = time.monotonic() - t
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    frames, samples, predictions = map(
        int, re.search(r"predictions\s+(\d+) / (\d+) / (\d+)", out).groups()
    )
    assert frames > 500 and samples > 500 and predictions > 100
    assert "mission                         downloaded from the vehicle" in out
    predicted = float(re.search(r"predicted flight time\s+([\d.]+) s", out).group(1))
    truth = float(re.search(r"true flight time\s+([\d.]+) s", out).group(1))
    assert truth == pytest.approx(598.6, abs=1.0)  # replay_logs/README.md: survey drains at 598.6 s
    assert abs(predicted - truth) / truth < 0.05
    assert re.search(r"remaining flight time\s+[\d.]+ s \(90% band", out)
    assert "alert at" in out
    assert wall < 30.0
