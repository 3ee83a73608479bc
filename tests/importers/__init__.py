"""Helpers shared by the importer tests: the real flight logs, and reading an import back.

The real logs stay where they are (``/work/shared/logs``, described in its README); a test
that needs one is skipped, saying so, when it is not there.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from uav_energy.logfile import LogReader

LOGS = Path(__file__).resolve().parents[2] / ".." / "shared" / "logs"
ULOG_NAME = "px4_v1.9_uavcan_quad_esc_rpm_auterion.ulg"
DATAFLASH_NAME = "ardupilot_copter3.6.7_quad_mission_battery_discuss39722.bin"
BETAFLIGHT_NAME = "betaflight4.5.1_3s_quad_erpm_battery_bblhelper_btfl_004.bbl"


def real_log(name: str) -> Path:
    """The path of a real flight log, or skip the test with the reason."""
    path = LOGS / name
    if not path.is_file():
        pytest.skip(f"real flight log {name} not found in {LOGS.resolve()} (see its README.md)")
    return path


@dataclass
class Imported:
    """What an imported MCAP holds: raw frames, decoded JSON per topic, the metadata."""

    frames: list[tuple[int, bytes]]
    json: dict[str, list[tuple[int, dict[str, Any]]]]
    metadata: dict[str, str]

    def messages(self, msgname: str) -> list[dict[str, Any]]:
        return [obj for _, obj in self.json.get(f"/mavlink/{msgname}", [])]

    def times_ns(self, msgname: str) -> list[int]:
        return [t for t, _ in self.json.get(f"/mavlink/{msgname}", [])]


def read_back(path: Path) -> Imported:
    json: dict[str, list[tuple[int, dict[str, Any]]]] = defaultdict(list)
    with LogReader(path) as reader:
        frames = list(reader.frames())
        for topic, t_ns, obj in reader.json_messages():
            json[topic].append((t_ns, obj))
        metadata = dict(reader.summary().metadata)
    return Imported(frames, dict(json), metadata)
