"""`uav-energy import` and `uav-energy replay` on the real PX4 log, as a user runs them."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from tests.cli_guard import run_process

ULOG = (
    Path(__file__).resolve().parents[2].parent
    / "shared"
    / "logs"
    / "px4_v1.9_uavcan_quad_esc_rpm_auterion.ulg"
)
pytestmark = pytest.mark.skipif(
    not ULOG.exists(), reason="the real logs in ../shared/logs are not here"
)


def test_import_command_writes_the_mcap_and_lists_what_it_converted(tmp_path):
    out = tmp_path / "px4.mcap"
    r = run_process(
        [sys.executable, "-m", "uav_energy", "import", str(ULOG), "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert "ESC_STATUS" in r.stdout and "BATTERY_STATUS" in r.stdout and out.stat().st_size > 10_000


def test_replay_reads_the_ulog_directly_and_reports_the_measured_charge(tmp_path):
    r = run_process(
        [sys.executable, "-m", "uav_energy", "replay", str(ULOG), "--headless", "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["imported_from"] == "ulog" and s["frames"] > 1000
    # the log's own battery monitor: +615.8 mAh during the log (README of ../shared/logs)
    assert s["consumed_measured_as"] == pytest.approx(615.8 * 3.6, rel=0.03)
