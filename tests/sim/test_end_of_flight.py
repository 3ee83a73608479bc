"""An honest end of flight: when no pack can power the rotors the vehicle cannot hold its
thrust; its rotors coast down, it comes down to the ground, lands and disarms, and says so."""

from __future__ import annotations

import itertools

import pytest

from uav_energy.errors import InfeasibleError
from uav_energy.logfile.reader import LogReader
from uav_energy.logfile.writer import LogWriter
from uav_energy.mavlink.dialect import mavlink
from uav_energy.missions import load_mission
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.sim.flight import FlightEngine, SimOptions, fly_to_empty
from uav_energy.sim.vehicle import EMPTY_TEXT, SyntheticVehicle, VehicleConfig

V = PHANTOM2_E300
# the survey at 40 m on one pack holding 4% of B: empty in the first lanes, in ~20 s
LOW = SimOptions(pack_count=1, initial_state_of_charge=(0.04,))
NS = 1e9


@pytest.fixture(scope="module")
def low_pack_flight(tmp_path_factory):
    path = tmp_path_factory.mktemp("end") / "end.mcap"
    sim = SyntheticVehicle(
        V,
        load_mission("survey"),
        LOW,
        VehicleConfig(connect="udpout:127.0.0.1:9", speed=0.0, start_unix_s=1.8e9),
    )
    with LogWriter(path, source="test") as w:
        sim.writer = w
        summary = sim.run()
        sim.write_truth_summary(summary)
    sim.link.close()
    topics = [
        "/mavlink/HEARTBEAT",
        "/mavlink/STATUSTEXT",
        "/mavlink/GLOBAL_POSITION_INT",
        "/mavlink/ESC_TELEMETRY_1_TO_4",
        "/mavlink/MISSION_ITEM_REACHED",
        "/truth/state",
    ]
    with LogReader(path) as r:
        msgs = [(topic, (t - 1.8e18) / NS, d) for topic, t, d in r.json_messages(topics)]
    return sim, summary, msgs


def _of(msgs, topic):
    return [(t, d) for top, t, d in msgs if top == topic]


def test_the_empty_time_keeps_its_meaning(low_pack_flight):
    _, summary, _ = low_pack_flight
    assert summary.empty_time_s == pytest.approx(fly_to_empty(V, load_mission("survey"), LOW))
    assert 10.0 < summary.empty_time_s < 40.0
    assert summary.disarm_time_s == pytest.approx(summary.empty_time_s + 3.9, abs=0.1)
    assert summary.sim_time_s == pytest.approx(summary.disarm_time_s + 5.0, abs=0.15)


def test_after_empty_the_vehicle_comes_down_to_the_ground_and_its_rotors_stop(low_pack_flight):
    _, summary, msgs = low_pack_flight
    empty, down = summary.empty_time_s, summary.disarm_time_s
    truth = _of(msgs, "/truth/state")
    heights = [d["position_m"][2] for t, d in truth if t >= empty]
    assert heights[0] == pytest.approx(40.0, abs=0.1)
    assert all(b <= a + 1e-9 for a, b in itertools.pairwise(heights[5:]))
    assert heights[-1] == 0.0
    for t, d in truth:
        if t > empty:  # undriven: no current, whatever the rotors still turn at
            assert d["discharge_current_a"] == 0.0 and d["rotor_currents_a"] == [0.0] * 4
    on_wire = _of(msgs, "/mavlink/GLOBAL_POSITION_INT")
    assert [d["relative_alt"] for t, d in on_wire if t >= down] == [0] * 50
    assert all(d["relative_alt"] > 1000 for t, d in on_wire if t < empty)
    esc = _of(msgs, "/mavlink/ESC_TELEMETRY_1_TO_4")
    assert all(d["rpm"] == [0] * 4 for t, d in esc if t >= empty + 0.4)
    assert any(0 < d["rpm"][0] < 9000 for t, d in esc if empty < t < empty + 0.4)  # coasting


def test_the_vehicle_disarms_on_the_ground_and_says_so(low_pack_flight):
    _, summary, msgs = low_pack_flight
    empty, down = summary.empty_time_s, summary.disarm_time_s
    armed = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    beats = _of(msgs, "/mavlink/HEARTBEAT")
    assert all(d["base_mode"] & armed for t, d in beats if t < down)
    assert any(empty < t < down for t, d in beats)  # armed while it comes down
    after = [d for t, d in beats if t > down]
    assert len(after) >= 4 and not any(d["base_mode"] & armed for d in after)
    assert all(d["system_status"] == mavlink.MAV_STATE_EMERGENCY for d in after)
    texts = [(t, d["severity"], d["text"]) for t, d in _of(msgs, "/mavlink/STATUSTEXT")]
    assert [x[1:] for x in texts] == [
        (mavlink.MAV_SEVERITY_CRITICAL, EMPTY_TEXT),
        (mavlink.MAV_SEVERITY_CRITICAL, "on the ground (hit at 14.3 m/s): disarmed"),
    ]
    assert texts[0][0] == pytest.approx(empty, abs=0.11)
    assert texts[1][0] == pytest.approx(down, abs=0.11)


def test_no_waypoint_is_reached_after_empty(low_pack_flight):
    _, summary, msgs = low_pack_flight
    assert not [
        t for t, _ in _of(msgs, "/mavlink/MISSION_ITEM_REACHED") if t > summary.empty_time_s
    ]


def test_the_descent_is_the_same_however_the_engine_is_stepped():
    coarse, fine = (FlightEngine(V, load_mission("survey"), LOW) for _ in range(2))
    coarse.advance(30.0)
    for _ in range(600):
        fine.advance(0.05)
    a, b = coarse.sample(), fine.sample()
    assert a.phase == b.phase == "empty"
    assert a.position_m == pytest.approx(b.position_m, abs=1e-9)
    assert a.rotor_speeds_rad_s == pytest.approx(b.rotor_speeds_rad_s, abs=1e-9)
    assert a.velocity_m_s == pytest.approx(b.velocity_m_s, abs=1e-9)


def test_an_empty_vehicle_takes_no_new_mission():
    eng = FlightEngine(V, load_mission("survey"), LOW)
    eng.advance(60.0)
    with pytest.raises(InfeasibleError, match="pack is empty"):
        eng.replace_mission(load_mission("survey"))
