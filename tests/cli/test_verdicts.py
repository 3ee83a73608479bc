"""A verdict needs the evidence behind it: no load (neither rotor speeds nor a measured current),
no feasibility verdict (tests/estimator/test_load_source.py); the data
health (data_status) and the energy left (energy_status) are two things, in every output
(issue 15, finding 6)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.cli_guard import run_cli
from uav_energy.estimator.prediction import ENERGY_STATUSES, energy_status
from uav_energy.logfile.reader import LogReader
from uav_energy.sinks.export import PREDICTION_SCHEMA

ROOT = Path(__file__).resolve().parents[2]
SURVEY = ROOT / "replay_logs" / "survey_drain.mcap"
DATAFLASH = (
    ROOT.parent / "shared" / "logs" / "ardupilot_copter3.6.7_quad_mission_battery_discuss39722.bin"
)


@pytest.mark.skipif(not DATAFLASH.exists(), reason="the real logs in ../shared/logs are not here")
def test_a_log_without_rotor_data_gets_a_verdict_from_its_measured_current_and_says_so():
    current = ["--rotor-source", "current"]  # the log's motor commands are the better rung
    r = run_cli(["replay", DATAFLASH, "--headless", *current])
    assert r.code == 0, r.stderr
    row = next(ln for ln in r.stdout.splitlines() if ln.startswith("load from"))
    assert "current only" in row and "measured battery current" in row
    s = json.loads(run_cli(["replay", DATAFLASH, "--headless", "--json", *current]).stdout)
    assert s["load_source"] == "current only" and s["last"]["load_source"] == "current only"
    # its own 10-item mission, priced with the model's currents scaled to what it draws,
    # against its own 20 Ah: feasible, with a margin
    assert s["last"]["mission_feasible"] is True and s["last"]["mission_margin_s"] > 0
    assert s["last"]["energy_status"] == "ok"
    assert s["verdict_note"] is None


def test_an_empty_pack_is_not_ok_in_the_summary_nor_in_the_export(tmp_path):
    out = tmp_path / "p.mcap"
    r = run_cli(["replay", SURVEY, "--headless", "--json", "--export", out])
    s = json.loads(r.stdout)
    assert s["last"]["data_status"] == "ok" and s["last"]["energy_status"] == "empty"
    seen: dict[str, float] = {}
    with LogReader(out) as reader:
        for _, _t, p in reader.json_messages(topics="/energy/prediction"):
            assert p["energy_status"] in ENERGY_STATUSES and isinstance(p["data_status"], str)
            seen.setdefault(p["energy_status"], p["elapsed_s"])
            if p["remaining_flight_time_s"] is not None and p["remaining_flight_time_s"] < 11:
                assert p["energy_status"] in ("critical", "empty"), p
    # the survey cannot be finished with the reserve (it drains the packs): unknown until
    # there is data, then warning, critical from "return now", empty at the end. The truth:
    # empty at 598.6 s; the return needs 20 s x 1.2 + 60 s = 84 s, so "return now" is due
    # when 84 s are left in truth, at 514.6 s
    assert list(seen) == ["unknown", "warning", "critical", "empty"]
    assert seen["warning"] < 6.0
    assert seen["critical"] == pytest.approx(514.6, abs=3.0)
    assert seen["empty"] == pytest.approx(598.6, abs=2.0)


def test_the_export_schema_has_both_statuses():
    props = PREDICTION_SCHEMA["properties"]
    assert props["data_status"] == {"type": "string"}
    assert props["energy_status"] == {"type": "string"}
    assert "status" not in props


BASE = dict(
    have_model_current=True,
    enough_evidence=True,
    empty=False,
    return_now=False,
    remaining_to_reserve_s=500.0,
    return_margin_s=300.0,
    mission_feasible=True,
    safety_margin_s=60.0,
)


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        ({}, "ok"),
        ({"have_model_current": False}, "unknown"),
        ({"enough_evidence": False}, "unknown"),
        ({"empty": True}, "empty"),
        ({"return_now": True}, "critical"),
        ({"remaining_to_reserve_s": 0.0}, "critical"),
        ({"mission_feasible": False}, "warning"),
        ({"return_margin_s": 59.0}, "warning"),
        ({"return_margin_s": 61.0}, "ok"),
        ({"return_margin_s": None, "remaining_to_reserve_s": 30.0}, "warning"),
        ({"return_margin_s": None, "remaining_to_reserve_s": 90.0}, "ok"),
        ({"return_margin_s": None, "remaining_to_reserve_s": None}, "ok"),
    ],
)
def test_energy_status_follows_the_evidence(change, expected):
    assert energy_status(**{**BASE, **change}) == expected
