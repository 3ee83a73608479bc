"""SIGINT/SIGTERM during an export finish the MCAP (valid, with its summary) and put it in
place; after SIGKILL the name given holds nothing half-written, and everything up to the
last flushed chunk is recoverable from the temporary file beside it (docs/log_format.md).
Each process goes through the input-hash guard (tests/cli_guard.py): the log it replays is
the same after a signal or a kill."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.cli_guard import GuardedProcess
from uav_energy.errors import LogFormatError
from uav_energy.logfile.reader import LogReader

ROOT = Path(__file__).resolve().parents[2]
SURVEY = ROOT / "replay_logs" / "survey_drain.mcap"


def _start(out: Path) -> GuardedProcess:
    return GuardedProcess(
        [
            sys.executable,
            "-m",
            "uav_energy",
            "replay",
            str(SURVEY),
            "--headless",
            "--speed",
            "20",
            "--export",
            str(out),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _partial(out: Path) -> Path | None:
    """The export while it is written: beside ``out``, under the guard's temporary name."""
    found = sorted(out.parent.glob(f"{out.stem}.partial-*{out.suffix}"))
    return found[0] if found else None


def _wait_for_data(out: Path, proc: GuardedProcess) -> Path:
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        partial = _partial(out)
        if partial is not None and partial.stat().st_size >= 20_000:
            break
        assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
        time.sleep(0.1)
    time.sleep(1.5)  # > the 1 s flush interval
    assert partial is not None
    assert not out.exists()  # the target appears only once the file is finished
    return partial


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_during_export_leaves_a_finished_valid_file(tmp_path, sig):
    out = tmp_path / "export.mcap"
    proc = _start(out)
    _wait_for_data(out, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert _partial(out) is None  # finished, then renamed into place
    with LogReader(out) as r:
        s = r.summary()
        n = sum(1 for _ in r.records())
    assert s.has_summary and s.problem is None
    assert n == s.message_count > 100


def test_after_sigkill_the_flushed_part_of_the_export_is_recoverable(tmp_path):
    out = tmp_path / "export.mcap"
    proc = _start(out)
    partial = _wait_for_data(out, proc)
    proc.kill()
    proc.communicate(timeout=30)
    assert not out.exists()  # no half-written file under the name the user gave
    got = 0
    with LogReader(partial) as r, pytest.raises(LogFormatError) as err:
        for _ in r.records():
            got += 1
    assert got > 100 and str(partial) in str(err.value)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_stops_the_simulator_with_its_recording_finished(tmp_path, sig):
    rec = tmp_path / "sim.mcap"
    proc = GuardedProcess(
        [
            sys.executable,
            "-m",
            "uav_energy",
            "sim",
            "--connect",
            "udpout:127.0.0.1:9",
            "--speed",
            "5",
            "--record",
            str(rec),
            "--quiet",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(3.0)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert "recorded" in out
    with LogReader(rec) as r:
        s = r.summary()
    assert s.has_summary and s.problem is None
    assert any(t.topic == "/truth/summary" for t in s.topics)
