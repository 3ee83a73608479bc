"""Logs for the batch tests: short simulator flights (60 s each, seeded vehicles drawn
within +-10% of the profile), recorded once per session; and how to read a batch's table."""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path
from typing import Any

import pytest

import uav_energy
from tests.cli_guard import main

FLIGHT_S = 60
LOG_COUNT = 10
DISCARD = "udpout:127.0.0.1:9"
"""The simulator's telemetry goes to the discard port: nothing listens, nothing is disturbed."""
SRC = Path(uav_energy.__file__).resolve().parents[1]


def record_flight(path: Path, seed: int, duration_s: float = FLIGHT_S) -> Path:
    argv = ["sim", "--mission", "survey", "--speed", "0", "--duration", str(duration_s)]
    argv += ["--seed", str(seed), "--perturb", "0.1", "--connect", DISCARD, "--quiet"]
    assert main([*argv, "--record", str(path)]) == 0
    return path


@pytest.fixture(scope="session")
def flight_logs(tmp_path_factory) -> list[Path]:
    """Ten recorded flights (read-only for the tests: copy before changing one)."""
    folder = tmp_path_factory.mktemp("fleet-logs")
    return [record_flight(folder / f"flight{seed:02d}.mcap", seed) for seed in range(1, 11)]


@pytest.fixture
def log_folder(tmp_path, flight_logs) -> Path:
    """A folder of its own holding copies of the flights."""
    folder = tmp_path / "logs"
    folder.mkdir()
    for p in flight_logs:
        shutil.copy(p, folder / p.name)
    return folder


def src_env() -> dict[str, str]:
    """The environment for a process that must run the code under test (a worker, the
    CLI): this ``src`` first on its path."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


def cli(*args: object) -> list[str]:
    """The command line of a ``uav-energy`` process."""
    return [sys.executable, "-m", "uav_energy", *map(str, args)]


def table(path: Path) -> list[dict[str, Any]]:
    """The rows of a batch's table, sorted by source."""
    import pyarrow.parquet as pq

    return sorted(pq.read_table(path).to_pylist(), key=lambda r: r["source"])


def without_timing(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    from uav_energy.fleet.schema import TIMING_COLUMNS

    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]
