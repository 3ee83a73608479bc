"""The input-hash guard of tests/cli_guard.py holds for whole processes too: a test that
starts ``python -m uav_energy ...`` (to send it a signal, to kill it) gets its input files
hashed before and checked after, like an in-process run.

Before, :func:`run_process` handed the parser ``-m uav_energy replay LOG``: the parser took
``uav_energy`` for the subcommand, found no input, and the guard hashed nothing; and the
tests that start a process with ``subprocess.Popen`` did not go through the guard at all."""

from __future__ import annotations

import shutil
import signal
import sys
import time
from pathlib import Path

import pytest

from tests import cli_guard
from tests.cli_guard import GuardedProcess, run_process

ROOT = Path(__file__).resolve().parents[2]
SURVEY = ROOT / "replay_logs" / "survey_drain.mcap"
# a stand-in for a command that writes over its input: appends a byte to its second argument
SPOILER = "import sys; open(sys.argv[2], 'ab').write(b'x')"


@pytest.fixture
def log(tmp_path: Path) -> Path:
    copy = tmp_path / "flight.mcap"
    shutil.copy(SURVEY, copy)
    return copy


@pytest.fixture
def hashed(monkeypatch) -> list[Path]:
    """Every file the guard hashes, in order."""
    seen: list[Path] = []
    digest = cli_guard._digest

    def recording(path: Path) -> str:
        seen.append(Path(path))
        return digest(path)

    monkeypatch.setattr(cli_guard, "_digest", recording)
    return seen


def test_run_process_hashes_the_inputs_of_python_m_uav_energy(log, hashed, tmp_path):
    mission = tmp_path / "m.toml"
    shutil.copy(ROOT / "src" / "uav_energy" / "data" / "missions" / "survey.toml", mission)
    cmd = [sys.executable, "-m", "uav_energy", "replay", log, "--headless", "--end", "1"]
    r = run_process([*cmd, "--mission", mission], timeout=120)
    assert r.returncode == 0, r.stderr
    assert hashed.count(log) == 2 and hashed.count(mission) == 2  # before and after


def test_run_process_fails_a_command_that_changes_its_input(log):
    with pytest.raises(AssertionError, match="was modified"):
        run_process([sys.executable, "-c", SPOILER, "replay", log])


def test_a_started_process_is_checked_once_it_has_ended(log):
    proc = GuardedProcess([sys.executable, "-c", SPOILER, "replay", log])
    with pytest.raises(AssertionError, match="was modified"):
        proc.communicate(timeout=30)


def test_a_started_process_killed_by_a_signal_is_checked_too(log, hashed):
    cmd = [sys.executable, "-m", "uav_energy", "replay", log, "--headless", "--speed", "0.001"]
    with GuardedProcess(cmd, stdout=-1, stderr=-1, text=True) as proc:
        time.sleep(2.0)
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=30)
    assert proc.returncode == 130
    assert hashed.count(log) == 2
