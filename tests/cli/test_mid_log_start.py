"""A window that starts mid-flight starts from the vehicle's state there, not from full
packs (issue 15, finding 7): the log before the start runs through the monitor first."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.cli_guard import run_cli
from uav_energy.estimator.config import MonitorConfig
from uav_energy.missions import load_mission
from uav_energy.pipeline import replay_log
from uav_energy.sinks.base import Callback

ROOT = Path(__file__).resolve().parents[2]
SURVEY = ROOT / "replay_logs" / "survey_drain.mcap"


def _predictions(start_s: float | None) -> dict[int, float | None]:
    got: dict[int, float | None] = {}
    config = MonitorConfig(mission=load_mission("survey"))
    replay_log(
        SURVEY,
        config,
        start_s=start_s,
        sinks=[Callback(lambda e: got.__setitem__(e.time_ns, e.prediction.predicted_flight_end_s))],
    )
    return got


def test_predictions_after_a_mid_log_start_are_those_of_the_whole_replay():
    whole = _predictions(None)
    window = _predictions(300.0)
    assert len(window) > 2500
    t_first = min(window)
    assert all(t >= t_first for t in window)
    after = {t: v for t, v in whole.items() if t >= t_first}
    assert window == after  # the same, bit for bit, from the window's first prediction on


def test_a_mid_log_start_reports_the_charge_used_and_the_empty_pack():
    s = json.loads(run_cli(["replay", SURVEY, "--headless", "--json", "--start", "300"]).stdout)
    full = json.loads(run_cli(["replay", SURVEY, "--headless", "--json"]).stdout)
    assert s["warm_up_s"] == 300.0
    assert s["consumed_measured_as"] == pytest.approx(full["consumed_measured_as"], rel=1e-9)
    # not the window's: the count from the start (each pack reports its own counter since
    # issue 17.5; the monitor reads the flying one's, pack 1 at the end: 28811 As, of which
    # it drew some 300 As inside the window)
    assert s["consumed_measured_as"] > 25_000
    assert s["last"]["remaining_flight_time_s"] == 0.0
    assert s["last"]["mission_feasible"] is False and s["last"]["energy_status"] == "empty"
    # checkpoints before the window have no prediction of their own
    assert s["predicted_end_at"]["50%"] is None  # 299.3 s: before the window
    assert s["predicted_end_at"]["80%"] == full["predicted_end_at"]["80%"]
