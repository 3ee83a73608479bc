"""The per-phase tally (issue 18, "per-phase charge and energy"): each instant classified by
the vehicle's motion, the airborne time told from the time armed on the ground, measured
energy from the battery reports, the model's charge shared out by phase time."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from uav_energy.estimator.phases import PHASES, phase_of
from uav_energy.samples import (
    BatterySample,
    HeartbeatSample,
    ParamSample,
    PositionSample,
    RotorSample,
)
from uav_energy.sinks.phase_tally import PhaseTally
from uav_energy.sources.replay import ReplayItem

NS = 1_000_000_000
T0 = 1_800_000_000 * NS
DT = 0.1
NAN = float("nan")


def at(t_s: float) -> int:
    return T0 + round(t_s * NS)


def heartbeat(t_s: float, armed: bool, autopilot: int = 3, sid: int = 1) -> HeartbeatSample:
    return HeartbeatSample(at(t_s), sid, 1, 2, autopilot, 4 if armed else 3, 128 if armed else 0)


def position(t_s: float, z_m: float, v: tuple[float, float, float]) -> PositionSample:
    return PositionSample(at(t_s), 1, (0.0, 0.0, z_m), v, source="LOCAL_POSITION_NED")


def battery(t_s: float, current_a: float, volts: float, bid: int = 0) -> BatterySample:
    src = "BATTERY_STATUS" if bid >= 0 else "SYS_STATUS"
    return BatterySample(at(t_s), 1, bid, volts, current_a, NAN, NAN, NAN, src)


def estimate(t_s: float, consumed_as: float) -> SimpleNamespace:
    return SimpleNamespace(
        prediction=SimpleNamespace(time_ns=at(t_s), consumed_model_as=consumed_as)
    )


SEGMENTS = (  # (from s, to s, velocity ENU) after arming at 1 s on the ground at z = 0
    (0.0, 4.0, (0.0, 0.0, 0.0)),  # on the ground (disarmed, then armed and still)
    (4.0, 14.0, (0.0, 0.0, 2.0)),  # climb to 20 m
    (14.0, 34.0, (5.0, 0.0, 0.0)),  # cruise 100 m
    (34.0, 44.0, (0.0, 0.0, 0.0)),  # hover at 20 m
    (44.0, 54.0, (0.0, 0.0, -2.0)),  # descent to the ground
    (54.0, 60.0, (0.0, 0.0, 0.0)),  # on the ground, disarmed at 57 s
)
CURRENT_A, VOLTS, MODEL_A = 20.0, 15.0, 10.0


def fly(tally: PhaseTally, *, hearts: bool = True, positions: bool = True) -> PhaseTally:
    """The flight of SEGMENTS at 10 Hz: battery 20 A at 15 V every 0.5 s, the model 10 A."""
    z = 0.0
    n = round(60.0 / DT)
    for k in range(n + 1):
        t = k * DT
        v = next(seg[2] for seg in SEGMENTS if seg[0] <= t + 1e-9 < seg[1]) if t < 60 else (0, 0, 0)
        samples = []
        if hearts and k % 10 == 0:
            samples.append(heartbeat(t, armed=1.0 <= t < 57.0))
        if positions:
            samples.append(position(t, z, v))
        if k % 5 == 0:
            samples.append(battery(t, CURRENT_A, VOLTS))
        tally.write_input(ReplayItem(at(t), None, None, samples))
        tally.write(estimate(t, MODEL_A * t))  # type: ignore[arg-type]
        z = max(0.0, z + v[2] * DT)
    return tally


def test_phase_thresholds_are_the_stated_ones():
    assert phase_of(0.99, 0.49) == "hover"
    assert phase_of(0.0, -0.49) == "hover"
    assert phase_of(1.0, 0.0) == "cruise"
    assert phase_of(5.0, 0.49) == "cruise"
    assert phase_of(0.2, 0.5) == "climb"
    assert phase_of(8.0, 0.6) == "climb"  # a climbing cruise counts as climb
    assert phase_of(3.0, -0.5) == "descent"


def test_a_flight_from_ground_to_ground_gives_each_phase_its_time_and_energy():
    r = fly(PhaseTally(11.1)).result()
    expected = {"climb": 10.0, "cruise": 20.0, "hover": 10.0, "descent": 10.0}
    assert r.phases is not None
    for name in PHASES:
        p = r.phases[name]
        assert p.time_s == pytest.approx(expected[name], abs=1e-6), name
        assert p.energy_j == pytest.approx(CURRENT_A * VOLTS * expected[name], rel=1e-9)
        assert p.charge_as == pytest.approx(CURRENT_A * expected[name], rel=1e-9)
        assert p.mean_current_a == pytest.approx(CURRENT_A)
        assert p.mean_power_w == pytest.approx(CURRENT_A * VOLTS)
        assert p.model_charge_as == pytest.approx(MODEL_A * expected[name], rel=1e-6)
        assert p.model_energy_j == pytest.approx(MODEL_A * VOLTS * expected[name], rel=1e-6)
    assert r.airborne_s == pytest.approx(
        50.0, abs=1e-6
    )  # the still stretches on the ground are not
    assert r.distance_m == pytest.approx(100.0, abs=1e-6)
    assert r.energy_j == pytest.approx(50.0 * CURRENT_A * VOLTS, rel=1e-9)
    assert r.ended_landed


def test_a_log_that_ends_armed_has_not_landed_and_its_last_still_stretch_is_a_hover():
    tally = PhaseTally(11.1)
    for k in range(100):  # armed, hovering at 30 m, the log stops
        t = k * DT
        tally.write_input(
            ReplayItem(at(t), None, None, [heartbeat(t, True), position(t, 30.0, (0.2, 0.0, 0.1))])
        )
    r = tally.result()
    assert r.phases is not None and r.phases["hover"].time_s == pytest.approx(9.9, abs=1e-6)
    assert not r.ended_landed
    assert r.energy_j is None and r.phases["hover"].energy_j is None  # no battery report


def test_without_position_the_armed_time_is_airborne_and_there_are_no_phases():
    r = fly(PhaseTally(11.1), positions=False).result()
    assert r.phases is None and r.distance_m is None
    assert "no position" in r.why_no_phases
    assert r.airborne_s == pytest.approx(56.0, abs=1e-6)  # armed 1 s .. 57 s
    assert r.charge_as == pytest.approx(56.0 * CURRENT_A, rel=1e-9)
    assert "armed time" in r.airborne_from


def test_without_heartbeat_the_whole_log_counts_as_armed():
    r = fly(PhaseTally(11.1), hearts=False).result()
    assert "no HEARTBEAT" in r.airborne_from
    # no arming seen: the still stretches cannot be told from a hover on the ground
    assert r.airborne_s == pytest.approx(60.0, abs=1e-6)
    assert not r.ended_landed


def test_the_packs_sum_and_sys_status_does_not_count_twice():
    tally = PhaseTally(11.1)
    for k in range(101):
        t = k * DT
        s = [heartbeat(t, True), position(t, 10.0, (4.0, 0.0, 0.0))]
        if k % 5 == 0:
            s += [
                battery(t, 30.0, 12.0, bid=-1),
                battery(t, 30.0, 12.0, 0),
                battery(t, -2.0, 12.5, 1),
            ]
        tally.write_input(ReplayItem(at(t), None, None, s))
    r = tally.result()
    assert r.phases is not None
    assert r.phases["cruise"].charge_as == pytest.approx(28.0 * 10.0, rel=1e-9)
    assert r.phases["cruise"].energy_j == pytest.approx((30 * 12.0 - 2 * 12.5) * 10.0, rel=1e-9)


def test_a_current_ramp_is_integrated_by_the_trapezoid_rule():
    """(held from report to report, a ramp of 0 -> 100 A over 10 s read each second gives
    450 As; the charge drawn was 500 As)"""
    tally = PhaseTally(11.1)
    for k in range(101):
        t = k * DT
        s = [heartbeat(t, True), position(t, 10.0, (4.0, 0.0, 0.0))]
        if k % 10 == 0:
            s.append(battery(t, 10.0 * t, 12.0))
        tally.write_input(ReplayItem(at(t), None, None, s))
    r = tally.result()
    assert r.charge_as == pytest.approx(500.0, rel=1e-9)


def test_another_components_heartbeat_does_not_disarm_the_vehicle():
    tally = PhaseTally(11.1)
    for k in range(100):
        t = k * DT
        s = [heartbeat(t, True), heartbeat(t, False, autopilot=8), position(t, 5.0, (3.0, 0, 0))]
        tally.write_input(ReplayItem(at(t), None, None, s))
    assert tally.result().airborne_s == pytest.approx(9.9, abs=1e-6)


def test_other_systems_are_not_tallied_and_the_vehicle_facts_are_kept():
    tally = PhaseTally(11.1, params=frozenset({"MOT_POLE_COUNT"}))
    items = [
        [heartbeat(0.0, True, sid=1)],
        [position(0.1, 5.0, (3.0, 0, 0))],
        [PositionSample(at(0.2), 2, (0.0, 0.0, 5.0), (50.0, 0, 0), source="LOCAL_POSITION_NED")],
        [ParamSample(at(0.3), 1, "MOT_POLE_COUNT", 14.0), ParamSample(at(0.3), 1, "OTHER", 1.0)],
        [RotorSample(at(0.4), 1, 0, (100.0, 100.0, 100.0, NAN, 0.0, 0.0))],
        [position(1.1, 5.0, (3.0, 0, 0))],
    ]
    for k, s in enumerate(items):
        tally.write_input(ReplayItem(at(0.1 * k), None, None, s))
    r = tally.result()
    assert r.system_id == 1 and r.vehicle_type == 2
    assert r.params == {"MOT_POLE_COUNT": 14.0}
    assert r.esc_channels == 3
    assert r.distance_m == pytest.approx(3.0, abs=1e-6)  # system 2's 50 m/s is not ours
