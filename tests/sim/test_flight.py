"""The flight engine's truth agrees with the model functions (no second copy of the physics)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_energy.errors import InfeasibleError
from uav_energy.missions.geo import GeoOrigin
from uav_energy.missions.mission import Mission
from uav_energy.missions.waypoint import Waypoint
from uav_energy.model import kibam
from uav_energy.model.hover import hover_current_a
from uav_energy.model.load import discharge_current_a, stage_battery_currents_a
from uav_energy.model.motor import rotor_current_a
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.paper.experiment import PAPER_EXPERIMENT, run_experiment
from uav_energy.sim.flight import FlightEngine, SimOptions

V = PHANTOM2_E300
ORIGIN = GeoOrigin(45.3876, -75.6960, 70.0)


def paper_mission(**kw) -> Mission:
    e = PAPER_EXPERIMENT
    base = dict(
        name="paper",
        origin=ORIGIN,
        start_m=e.initial_m,
        waypoints=(
            Waypoint(e.destination_m, hold_s=e.hover_duration_s, comm_power_w=e.comm_power_w),
        ),
        external_force_n=e.external_force_n,
        dlc_source_m=e.dlc_source_m,
    )
    base.update(kw)
    return Mission(**base)


def test_truth_charge_over_the_paper_leg_and_hover_equals_the_model():
    eng = FlightEngine(V, paper_mission(dlc_source_m=None), SimOptions(pack_count=1))
    res = run_experiment()
    leg_s = float(res.plan.travel_time_s)
    eng.advance(leg_s + PAPER_EXPERIMENT.hover_duration_s)
    stage_i = stage_battery_currents_a(V, float(res.plan.rotor_speed_rad_s), "paper")
    expected = float(np.dot(stage_i, res.plan.stage_durations_s)) + res.hover_comm_charge_as
    assert eng.sample().consumed_charge_as == pytest.approx(expected, rel=1e-9)


def test_truth_wells_follow_the_kibam_closed_form_over_the_stage_profile():
    eng = FlightEngine(V, paper_mission(dlc_source_m=None), SimOptions(pack_count=1))
    res = run_experiment()
    stage_i = stage_battery_currents_a(V, float(res.plan.rotor_speed_rad_s), "paper")
    profile = [
        kibam.CurrentSegment(-float(i), float(t))
        for i, t in zip(stage_i, res.plan.stage_durations_s, strict=True)
    ]
    eng.advance(float(res.plan.travel_time_s))
    want = kibam.run_profile(V.battery, kibam.KibamState.full(V.battery), profile)[-1]
    got = eng.sample().packs[0]
    assert got.available_charge_as == pytest.approx(want.available_charge_as, rel=1e-12)
    assert got.bound_charge_as == pytest.approx(want.bound_charge_as, rel=1e-12)


def test_every_sample_uses_the_model_currents():
    eng = FlightEngine(V, paper_mission(), SimOptions())
    for _ in range(300):
        eng.advance(0.05)
        s = eng.sample()
        speeds = np.array(s.rotor_speeds_rad_s)
        np.testing.assert_allclose(s.rotor_currents_a, rotor_current_a(V.motor, speeds), rtol=1e-13)
        want = discharge_current_a(V, speeds, 0.0, s.comm_power_w, "paper")
        assert s.discharge_current_a == pytest.approx(float(want), rel=1e-13)


def test_hover_draws_the_hover_current_and_charges_the_second_pack_at_i_ch():
    eng = FlightEngine(V, paper_mission(), SimOptions(initial_state_of_charge=(1.0, 0.5)))
    eng.advance(float(run_experiment().plan.travel_time_s) + 5.0)
    s = eng.sample()
    assert s.phase == "hover"
    want = float(hover_current_a(V.motor, V.airframe, PAPER_EXPERIMENT.external_force_n)) + 5.0
    assert s.discharge_current_a == pytest.approx(want, rel=1e-12)
    assert s.charge_current_a == pytest.approx(V.battery.max_charge_current_a, rel=1e-12)
    assert s.packs[1].role == "charging" and s.packs[1].current_a == pytest.approx(10.0)


def test_the_pack_empties_when_y1_reaches_zero_and_the_second_pack_takes_over():
    eng = FlightEngine(V, paper_mission(dlc_source_m=None), SimOptions(pack_count=2))
    eng.advance(400.0)
    events = [e.kind for e in eng.pop_events()]
    assert "swap" in events
    s = eng.sample()
    assert s.active_pack == 1
    assert s.packs[0].available_charge_as == pytest.approx(
        0.0, abs=20.0
    )  # recovered a little since
    eng.advance(400.0)
    assert eng.empty_time_s is not None and eng.sample().phase == "empty"
    assert eng.sample().discharge_current_a == 0.0


def test_single_pack_empty_time_matches_the_closed_form_root():
    eng = FlightEngine(
        V,
        paper_mission(
            dlc_source_m=None, waypoints=(Waypoint(PAPER_EXPERIMENT.initial_m, hold_s=0.0),)
        ),
        SimOptions(pack_count=1),
    )
    eng.advance(400.0)
    i_hover = float(hover_current_a(V.motor, V.airframe, PAPER_EXPERIMENT.external_force_n))
    # zero-length leg then loitering with comm power 0 at the hover current
    want = kibam.time_to_empty_s(V.battery, kibam.KibamState.full(V.battery), -i_hover)
    assert eng.empty_time_s == pytest.approx(want, rel=1e-9)


def test_motor_lag_makes_speeds_approach_their_commands():
    eng = FlightEngine(V, paper_mission(), SimOptions(motor_lag_s=0.05, physics_dt_s=0.005))
    eng.advance(2.0)  # in stage 2: all rotors commanded to v_max
    s = eng.sample()
    assert s.stage == 2
    assert max(abs(v - V.airframe.max_rotor_speed_rad_s) for v in s.rotor_speeds_rad_s) < 1.0
    assert all(math.isfinite(a) for a in s.rotor_accels_rad_s2)


def test_a_mission_the_uav_cannot_fly_is_refused_up_front():
    with pytest.raises(InfeasibleError, match=r"maximum thrust|hover speed"):
        FlightEngine(V, paper_mission(external_force_n=(-15.0, 3.0, -12.74)), SimOptions())


def test_replaced_mission_starts_after_the_current_leg():
    eng = FlightEngine(V, paper_mission(), SimOptions())
    eng.advance(1.0)
    new = paper_mission(waypoints=(Waypoint((0.0, 0.0, 30.0), hold_s=1.0),))
    eng.replace_mission(new)
    eng.advance(10.0)  # the leg ends at 11.72 s
    assert eng.mission is not new
    eng.advance(1.0)
    assert eng.mission is new
    assert "mission_replaced" in [e.kind for e in eng.pop_events()]


def test_power_balance_truth_does_not_depend_on_how_time_is_advanced():
    """The power balance divides by the pack voltage, which falls as the pack drains: the
    engine steps at physics_dt_s however large a step it is asked for (it took a whole stage
    or hold at one voltage: 3689.9 As in 10 s calls vs 3698.7 As in 0.02 s ones)."""
    drawn = []
    for step_s in (10.0, 0.02):
        engine = FlightEngine(V, paper_mission(), SimOptions(current_mode="power_balance"))
        while engine.t < 40.0 - 1e-9:  # the leg, the 20 s hold, and some loitering
            engine.advance(min(step_s, 40.0 - engine.t))
        drawn.append(engine.sample().consumed_charge_as)
    assert drawn[0] == pytest.approx(drawn[1], rel=1e-7)
