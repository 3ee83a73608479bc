"""The replay summary's flight figures (issue 18's per-phase energy, the keys issue 20's batch
reads): on the real logs against what ../shared/logs/README.md says of them, and on
simulated flights against the simulator's truth."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from tests.cli_guard import run_cli
from uav_energy.estimator.phases import PHASES, phase_of
from uav_energy.logfile.reader import LogReader

ROOT = Path(__file__).resolve().parents[2]
LOGS = ROOT.parent / "shared" / "logs"
PX4 = LOGS / "px4_v1.9_uavcan_quad_esc_rpm_auterion.ulg"
ARDUPILOT = LOGS / "ardupilot_copter3.6.7_quad_mission_battery_discuss39722.bin"
BETAFLIGHT = LOGS / "betaflight4.5.1_3s_quad_erpm_battery_bblhelper_btfl_004.bbl"
SURVEY = ROOT / "replay_logs" / "survey_drain.mcap"
PHASE_KEYS = {
    "time_s",
    "energy_j",
    "charge_as",
    "mean_current_a",
    "mean_power_w",
    "model_energy_j",
    "model_charge_as",
}
VEHICLE_KEYS = {"system_id", "autopilot_uid", "board", "serial", "firmware"}
DESCRIBED = {"cell_count", "pole_pairs", "motor_count"}
MAH = 3.6  # As

CLIMB_MISSION = """
name = "climb-cruise-descent"
start_m = [0.0, 0.0, 10.0]
[origin]
lat_deg = 45.3876
lon_deg = -75.6960
alt_amsl_m = 70.0
[[waypoint]]
position_m = [0.0, 0.0, 40.0]
hold_s = 5.0
[[waypoint]]
position_m = [200.0, 0.0, 40.0]
hold_s = 5.0
[[waypoint]]
position_m = [200.0, 0.0, 15.0]
hold_s = 5.0
"""

_cache: dict[Path, dict] = {}  # type: ignore[type-arg]


def summary(log: Path) -> dict:  # type: ignore[type-arg]
    if not log.exists():
        pytest.skip("the real logs in ../shared/logs are not here")
    if log.suffix == ".bbl":
        pytest.importorskip("orangebox")
    if log not in _cache:
        r = run_cli(["replay", log, "--headless", "--json"])
        assert r.code == 0, r.stderr
        _cache[log] = json.loads(r.stdout)
    return _cache[log]


def truth_by_phase(path: Path) -> tuple[dict[str, list[float]], float]:
    """The simulator's truth, each interval classified by the true velocity with the
    tally's rule: {phase: [time s, net energy drawn from the packs J]}, airborne s."""
    out = {p: [0.0, 0.0] for p in PHASES}
    airborne = 0.0
    prev = None
    with LogReader(path) as r:
        for _, _, v in r.json_messages("/truth/state"):
            if prev is not None and prev["armed"] and prev["position_m"][2] > 0.01:
                dt = v["time_s"] - prev["time_s"]
                vx, vy, vz = prev["velocity_m_s"]
                energy = sum(p["consumed_energy_j"] for p in v["packs"]) - sum(
                    p["consumed_energy_j"] for p in prev["packs"]
                )
                cell = out[phase_of(math.hypot(vx, vy), vz)]
                cell[0] += dt
                cell[1] += energy
                airborne += dt
            prev = v
    return out, airborne


@pytest.mark.parametrize("log", [PX4, ARDUPILOT, BETAFLIGHT], ids=lambda p: p.suffix)
def test_the_summary_has_the_keys_the_batch_reads_and_every_null_says_why(log):
    s = summary(log)
    for key in ("airborne_s", "distance_m", "energy_j", "charge_as", "start_time_utc"):
        assert key in s
    assert set(s["vehicle"]) >= VEHICLE_KEYS | DESCRIBED
    for key in DESCRIBED:
        assert set(s["vehicle"][key]) == {"value", "origin"} and s["vehicle"][key]["origin"]
    na = s["not_available"]
    for key in VEHICLE_KEYS:
        assert (s["vehicle"][key] is None) == (f"vehicle.{key}" in na), key
    for key in ("distance_m", "energy_j", "charge_as", "start_time_utc", "phases"):
        assert (s[key] is None) == (key in na), key
    for name, row in (s["phases"] or {}).items():
        assert set(row) == PHASE_KEYS
        for key, value in row.items():
            assert (value is None) == (f"phases.{name}.{key}" in na), (name, key)


def test_px4_log_starts_airborne_and_lands_before_its_land_detector_says_so(tmp_path):
    """README: 44.0 s, starts airborne, lands at 42.9 s (of the ULog's clock); +615.8 mAh
    during the log; 6S."""
    s = summary(PX4)
    from uav_energy.importers import import_log

    report = import_log(PX4, tmp_path / "px4.mcap")
    assert report.start_unix_ns is not None and report.source_start_unix_ns is not None
    lead_s = (
        report.start_unix_ns - report.source_start_unix_ns
    ) / 1e9  # ULog start -> first message
    touchdown_s = lead_s + s["airborne_s"]  # airborne from the first message on
    assert 40.9 <= touchdown_s <= 42.9  # the detector confirms a landing after touchdown
    assert s["ended_landed"]
    assert 0.9 * 615.8 * MAH <= s["charge_as"] <= 615.8 * MAH  # the minutes on the ground are not
    assert s["start_time_utc"].startswith("2019-05-13T")
    assert s["vehicle"]["cell_count"] == {"value": 6, "origin": "parameter BAT_N_CELLS"}
    assert s["vehicle"]["autopilot_uid"] == "000100000000383938303138510c00430026"
    phased = sum(p["time_s"] for p in s["phases"].values())
    assert s["airborne_s"] - 0.1 < phased <= s["airborne_s"]  # but before the first position
    assert s["phases"]["cruise"]["time_s"] > 10  # the mission legs before RTL (22.1 s)


def test_ardupilot_log_ends_in_a_crash_so_it_has_not_landed():
    """README: 80.5 s, ends in a crash; BAT 12.3-16.4 V (4S), 226.6 mAh; quad X."""
    s = summary(ARDUPILOT)
    assert not s["ended_landed"]
    assert s["charge_as"] < 226.6 * MAH  # the time armed on the ground is not airborne
    assert 30.0 < s["airborne_s"] < 80.5 - 30.0  # armed at 31 s on the ground, took off later
    assert s["vehicle"]["cell_count"]["value"] == 4
    assert s["vehicle"]["cell_count"]["origin"].startswith("measured")
    assert s["vehicle"]["motor_count"] == {"value": 4, "origin": "parameter FRAME_CLASS 1"}
    assert s["vehicle"]["firmware"] == "ArduCopter V3.6.7 (38b8af17)"
    assert s["start_time_utc"].startswith("2019-03-13T")


def test_betaflight_log_has_no_position_and_no_clock():
    """README: log 2 is 24.6 s, 3S, 14-pole motors, integral ~229 mAh, no GPS."""
    s = summary(BETAFLIGHT)
    assert s["phases"] is None and "no position" in s["not_available"]["phases"]
    assert s["airborne_s"] == pytest.approx(24.6, abs=0.1)  # armed throughout (logged while armed)
    assert s["charge_as"] == pytest.approx(229 * MAH, rel=0.02)
    assert s["vehicle"]["pole_pairs"]["value"] == 7
    assert "MOT_POLE_COUNT 14" in s["vehicle"]["pole_pairs"]["origin"]
    assert s["vehicle"]["cell_count"] == {"value": 3, "origin": "parameter VBAT_CELL_COUNT"}
    assert s["start_time_utc"] is None
    assert "no clock of its own" in s["not_available"]["start_time_utc"]


@pytest.fixture(scope="module")
def climb_log(tmp_path_factory):  # type: ignore[no-untyped-def]
    d = tmp_path_factory.mktemp("climb")
    mission = d / "climb.toml"
    mission.write_text(CLIMB_MISSION)
    out = d / "climb.mcap"
    argv = ["sim", "--mission", mission, "--speed", "0", "--duration", "60", "--record", out]
    r = run_cli([*argv, "--connect", "udpout:127.0.0.1:9"])  # the discard port
    assert r.code == 0, r.stderr
    return out


def test_a_simulated_climb_cruise_descent_matches_the_truth_phase_for_phase(climb_log):
    truth, airborne = truth_by_phase(climb_log)
    r = run_cli(["replay", climb_log, "--headless", "--json"])
    s = json.loads(r.stdout)
    assert s["airborne_s"] == pytest.approx(airborne, abs=0.15)
    for name in PHASES:
        t_s, e_j = truth[name]
        assert t_s > 3.0, name  # the mission flies each phase
        got = s["phases"][name]
        assert got["time_s"] == pytest.approx(t_s, abs=0.15), name
        # BATTERY_STATUS at 2 Hz against the truth's 10 Hz: a few % on a 4 s phase
        assert got["energy_j"] == pytest.approx(e_j, rel=0.035), name
    total = sum(e for _, e in truth.values())
    assert s["energy_j"] == pytest.approx(total, rel=0.01)
    assert s["distance_m"] == pytest.approx(200.0, rel=0.01)


def test_a_flight_to_empty_that_lands_shows_the_per_phase_table():
    s = json.loads(run_cli(["replay", SURVEY, "--headless", "--json"]).stdout)
    truth, airborne = truth_by_phase(SURVEY)
    assert s["ended_landed"]
    assert s["airborne_s"] == pytest.approx(airborne, abs=0.15)  # to the ground, not the disarm
    assert s["phases"]["descent"]["time_s"] == pytest.approx(truth["descent"][0], abs=0.15)
    for name in ("hover", "cruise"):
        assert s["phases"][name]["energy_j"] == pytest.approx(truth[name][1], rel=0.02), name
    text = run_cli(["replay", SURVEY, "--headless"]).stdout
    rows = [ln for ln in text.splitlines() if ln.startswith("phase ")]
    assert [r.split("  ", 1)[0].strip() for r in rows] == [f"phase {p}" for p in PHASES]
    for line in text.splitlines():
        label, _, value = line.strip().partition("  ")
        assert label.strip() and value.strip(), line
