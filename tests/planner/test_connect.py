"""`plan --connect URL`: the mission downloaded from a live vehicle with the mission protocol
(the project's simulated vehicle on loopback), read as the same items from a log are; a
silent address, or two missions at once, is one line."""

from __future__ import annotations

import json
import socket
import threading

import pytest

from tests.cli_guard import run_cli
from uav_energy.errors import InputError
from uav_energy.missions import load_mission
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.planner import plan_mission
from uav_energy.planner.mission_download import mission_from_vehicle
from uav_energy.planner.mission_source import MissionRecord, mission_from_record
from uav_energy.sim.flight import SimOptions
from uav_energy.sim.vehicle import SyntheticVehicle, VehicleConfig

V = PHANTOM2_E300


def _port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def vehicle():
    """The simulated vehicle flying the survey, sending to a free loopback port."""
    port = _port()
    sim = SyntheticVehicle(
        V,
        load_mission("survey"),
        SimOptions(),
        VehicleConfig(connect=f"udpout:127.0.0.1:{port}", speed=1.0, duration_s=60.0),
    )
    stop = threading.Event()
    t = threading.Thread(target=sim.run, kwargs={"stop": stop}, daemon=True)
    t.start()
    yield f"udpin:127.0.0.1:{port}", sim
    stop.set()
    t.join(10)
    sim.link.close()


def test_the_downloaded_mission_is_the_vehicles_items_read_as_a_logs(vehicle):
    url, sim = vehicle
    mission, notes = mission_from_vehicle(url, timeout_s=20.0)
    items = tuple(load_mission("survey").to_items())  # what the vehicle's mission server holds
    same, _ = mission_from_record("items", MissionRecord(items, len(items), None, None), "items")
    assert [w.position_m for w in mission.waypoints] == [w.position_m for w in same.waypoints]
    assert [w.hold_s for w in mission.waypoints] == [w.hold_s for w in same.waypoints]
    assert mission.origin == same.origin
    a, b = plan_mission(mission, V), plan_mission(same, V)
    assert a.total_charge_as == pytest.approx(b.total_charge_as, rel=1e-12)
    assert len(mission.waypoints) == 48
    assert notes[0].startswith("mission downloaded from system 1")
    assert sim.received > 0  # it heard the ground station (heartbeats, the requests)


def test_plan_connect_prints_the_plan_of_the_vehicles_mission(vehicle):
    url, _ = vehicle
    r = run_cli(["plan", "--connect", url, "--connect-timeout", "20", "--json"])
    assert r.code == 0, r.stderr
    out = json.loads(r.stdout)
    assert len(out["legs"]) == 48 and out["mission"] == "vehicle-1"
    assert any("mission downloaded" in n for n in out["notes"])


def test_a_silent_address_is_one_line_after_the_timeout():
    with pytest.raises(InputError, match=r"no vehicle heard in 0\.3 s"):
        mission_from_vehicle(f"udpin:127.0.0.1:{_port()}", timeout_s=0.3)
    r = run_cli(["plan", "--connect", f"udpin:127.0.0.1:{_port()}", "--connect-timeout", "0.3"])
    assert r.code == 2 and len(r.error_lines) == 1 and "no vehicle heard" in r.error_lines[0]


@pytest.mark.parametrize(
    ("args", "code", "says"),
    [
        ([], 2, "needs one mission"),
        (["survey", "--connect", "udpin:127.0.0.1:14550"], 2, "needs one mission"),
        (["--connect", "udpin:10.1.2.3:14550"], 4, "--allow-remote"),  # a link error, as live's
        (["--connect", "notaurl"], 4, "connection string"),
    ],
)
def test_no_mission_or_two_or_a_bad_address_is_one_line(args, code, says):
    r = run_cli(["plan", *args])
    assert r.code == code and len(r.error_lines) == 1, r.stderr
    assert says in r.error_lines[0]
