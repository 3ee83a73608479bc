"""`plan LOG`: the mission a flight log holds (its MISSION_ITEM_INT messages, as the importers
write them from DataFlash CMD, ULog setpoints or a tlog), placed at the log's home; a log
with no mission, or half of one, is one line saying so."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from tests.cli_guard import run_cli
from uav_energy.errors import InputError
from uav_energy.logfile.writer import LogWriter
from uav_energy.mavlink import encode
from uav_energy.mavlink.dialect import mavlink
from uav_energy.mavlink.mission_protocol import item_to_message
from uav_energy.missions import MissionItem, load_mission
from uav_energy.missions.waypoints_file import loads_waypoints
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.planner import plan_mission
from uav_energy.planner.mission_source import load_plan_mission, mission_from_log

ROOT = Path(__file__).resolve().parents[2]
LOGS = ROOT.parent / "shared" / "logs"
ARDUPILOT_BIN = LOGS / "ardupilot_copter3.6.7_quad_mission_battery_discuss39722.bin"
PX4_ULG = LOGS / "px4_v1.9_uavcan_quad_esc_rpm_auterion.ulg"
V = PHANTOM2_E300
T0 = 1_800_000_000_000_000_000

WAYPOINTS = (
    "QGC WPL 110\n"
    "0\t1\t0\t16\t0\t0\t0\t0\t45.3850000\t-75.7000000\t70.0\t1\n"
    "1\t0\t3\t16\t5\t0\t0\t0\t45.3859000\t-75.7000000\t30.0\t1\n"
    "2\t0\t3\t19\t20\t0\t0\t0\t45.3859000\t-75.6987000\t40.0\t1\n"
    "3\t0\t3\t178\t1\t8\t-1\t0\t0\t0\t0\t1\n"
    "4\t0\t3\t16\t0\t0\t0\t0\t45.3850000\t-75.6987000\t30.0\t1\n"
    "5\t0\t3\t20\t0\t0\t0\t0\t0\t0\t0\t1\n"
)


def _write_log(path, items, *, home=None, count=None, decoded=True):
    """A log as a ground station's recording of a mission download: HOME_POSITION, then
    MISSION_COUNT and the MISSION_ITEM_INT messages."""
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    msgs = []
    if home is not None:
        msgs.append(
            encode.home_position(lat_deg=home[0], lon_deg=home[1], alt_amsl_m=home[2], time_us=0)
        )
    msgs.append(
        mavlink.MAVLink_mission_count_message(255, 0, len(items) if count is None else count)
    )
    msgs += [item_to_message(it, 255, 0) for it in items]
    with LogWriter(path, source="test") as w:
        for k, m in enumerate(msgs):
            w.write_mavlink(m.pack(mav), m, T0 + k * 1_000_000, decoded=decoded)
    return path


def _items():
    return list(loads_waypoints(WAYPOINTS, source="m.waypoints").mission.to_items())


@pytest.mark.parametrize("decoded", [True, False], ids=["json-topics", "raw-frames-only"])
def test_a_logged_mission_prices_as_the_same_waypoints_file(tmp_path, decoded):
    wp = loads_waypoints(WAYPOINTS, source="m.waypoints").mission
    log = _write_log(tmp_path / "download.mcap", wp.to_items(), decoded=decoded)
    mission, notes = mission_from_log(log)
    assert mission.origin == wp.origin  # item 0, in degE7 as the file gives it
    assert [w.position_m for w in mission.waypoints] == pytest.approx(
        [w.position_m for w in wp.waypoints],
        abs=0.02,  # degE7 rounding: 1.1 cm
    )
    a, b = plan_mission(mission, V), plan_mission(wp, V)
    assert a.total_time_s == pytest.approx(b.total_time_s, rel=1e-4)
    assert a.total_charge_as == pytest.approx(b.total_charge_as, rel=1e-4)
    assert any("item 0 home" in n for n in notes)
    assert any("home from mission item 0" in n for n in notes)


def test_a_ground_stations_tlog_of_a_mission_download_gives_the_mission(tmp_path):
    """A .tlog (8-byte big-endian Unix us, then the frame), as QGC and MAVProxy write it,
    imported first."""
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    items = _items()
    msgs = [mavlink.MAVLink_mission_count_message(255, 0, len(items))]
    msgs += [item_to_message(it, 255, 0) for it in items]
    tlog = tmp_path / "download.tlog"
    tlog.write_bytes(
        b"".join((T0 // 1000 + k).to_bytes(8, "big") + m.pack(mav) for k, m in enumerate(msgs))
    )
    r = run_cli(["plan", tlog, "--json"])
    assert r.code == 0, r.stderr
    out = json.loads(r.stdout)
    wp = loads_waypoints(WAYPOINTS, source="m.waypoints").mission
    assert len(out["legs"]) == len(wp.waypoints)
    assert out["total_charge_as"] == pytest.approx(plan_mission(wp, V).total_charge_as, rel=1e-4)
    assert out["notes"][0] == f"mission from the log: {len(items)} items (item 0 home)"


def test_the_home_position_of_the_log_is_the_origin_when_it_has_one(tmp_path):
    home = (45.3851, -75.7001, 71.5)
    log = _write_log(tmp_path / "m.mcap", _items(), home=home)
    mission, notes = mission_from_log(log)
    assert (mission.origin.lat_deg, mission.origin.lon_deg) == pytest.approx(home[:2], abs=1e-7)
    assert mission.origin.alt_amsl_m == pytest.approx(home[2], abs=1e-3)
    assert any("HOME_POSITION" in n for n in notes)
    # the first waypoint, 0.0009 deg north of item 0 and 0.0001 deg south of this home
    assert mission.waypoints[0].position_m[1] == pytest.approx(0.0008 * 111_132, rel=2e-3)


def test_a_log_without_a_mission_is_one_line_saying_what_to_do(tmp_path):
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    path = tmp_path / "hover.mcap"
    with LogWriter(path, source="test") as w:
        m = encode.heartbeat(armed=True, active=True)
        w.write_mavlink(m.pack(mav), m, T0)
    r = run_cli(["plan", path])
    assert r.code == 2 and len(r.error_lines) == 1, r.stderr
    assert "holds no mission" in r.error_lines[0] and ".waypoints" in r.error_lines[0]


def test_items_of_a_logged_mission_that_are_not_flown_are_listed(tmp_path):
    items = _items()
    do = MissionItem(seq=2, command=178, frame=2, param1=1.0, param2=8.0, param3=-1.0)
    items = [*items[:2], do, *(dataclasses.replace(it, seq=it.seq + 1) for it in items[2:])]
    mission, notes = mission_from_log(_write_log(tmp_path / "m.mcap", items))
    assert len(mission.waypoints) == len(_items()) - 1  # home is not a waypoint
    assert any("ignored" in n and "DO_CHANGE_SPEED" in n for n in notes), notes


def test_half_a_mission_is_refused_in_one_line(tmp_path):
    log = _write_log(tmp_path / "cut.mcap", _items()[:3], count=6)
    with pytest.raises(InputError, match=r"the log gave 3 of the mission's 6 items \(seq 0-2\)"):
        mission_from_log(log)


def test_items_with_no_home_anywhere_are_refused(tmp_path):
    items = [it for it in _items() if it.seq > 0]
    items = [dataclasses.replace(it, seq=it.seq - 1) for it in items]  # PX4: no home slot
    with pytest.raises(InputError, match="no home position"):
        mission_from_log(_write_log(tmp_path / "px4.mcap", items))


def test_a_simulator_log_gives_the_built_in_mission_it_names():
    mission, notes = load_plan_mission(ROOT / "replay_logs" / "survey_drain.mcap")
    assert mission == load_mission("survey")
    assert "built-in mission 'survey'" in notes[0]


@pytest.mark.skipif(not ARDUPILOT_BIN.is_file(), reason="../shared/logs not present")
def test_the_ardupilot_dataflash_log_gives_its_ten_item_mission():
    """home, a waypoint at 30 m, seven 30 s loiters climbing to 90 m, RTL (logs/README.md)."""
    r = run_cli(["plan", ARDUPILOT_BIN, "--json"])
    assert r.code == 0, r.stderr
    out = json.loads(r.stdout)
    legs = out["legs"]
    assert [leg["hold_s"] for leg in legs].count(30.0) == 7
    assert [leg["end_m"][2] for leg in legs[1:8]] == pytest.approx([30, 40, 50, 60, 70, 80, 90])
    assert legs[-1]["end_m"] == pytest.approx([0.0, 0.0, 0.0])  # RTL: home, on the ground
    assert out["total_time_s"] > 7 * 30.0
    assert any("HOME_POSITION" in n for n in out["notes"])
    assert any("CMD" in n for n in out["notes"])


@pytest.mark.skipif(not PX4_ULG.is_file(), reason="../shared/logs not present")
def test_the_px4_ulog_says_its_mission_was_reconstructed_from_setpoints():
    mission, notes = mission_from_log(PX4_ULG)
    assert len(mission.waypoints) >= 6
    assert any("reconstructed from setpoints" in n for n in notes)
