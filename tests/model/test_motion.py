"""Six-stage legs, Lemma 2 attitude and hover: the corrected geometry, feasibility errors."""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from uav_energy.errors import InfeasibleError
from uav_energy.model.attitude import attitude_from_thrust, thrust_direction
from uav_energy.model.hover import hover_rotor_speed_rad_s
from uav_energy.model.motion import (
    leg_stage_durations_floats,
    plan_leg,
    printed_force_n,
    travel_forces_n,
)
from uav_energy.model.motor import coefficients
from uav_energy.model.params import PHANTOM2_E300
from uav_energy.paper.experiment import PAPER_EXPERIMENT, PAPER_HOVER_SPEED_RAD_S, run_experiment

AF = PHANTOM2_E300.airframe
C = coefficients(PHANTOM2_E300.motor)
FE = np.array(PAPER_EXPERIMENT.external_force_n)
REF = json.loads((Path(__file__).parent / "data" / "independent_reference.json").read_text())

vectors = st.tuples(*[st.floats(-50, 50)] * 3).map(np.array)


def test_hover_speed_reproduces_the_papers_956_29_within_0_01_percent():
    v_h = float(hover_rotor_speed_rad_s(AF, FE))
    assert v_h == pytest.approx(PAPER_HOVER_SPEED_RAD_S, rel=1e-4)


@settings(max_examples=300, deadline=None)
@given(vectors)
def test_attitude_is_the_exact_inverse_of_the_thrust_direction(u):
    n = np.linalg.norm(u)
    assume(n > 1e-6)
    back = thrust_direction(attitude_from_thrust(u))
    np.testing.assert_allclose(back, u / n, atol=1e-12)


@settings(max_examples=300, deadline=None)
@given(vectors, st.floats(0.0, 14.0))
def test_travel_forces_use_exactly_the_maximum_thrust(direction, fe_scale):
    assume(np.linalg.norm(direction) > 1e-3)
    w = direction / np.linalg.norm(direction)
    fe = FE / np.linalg.norm(FE) * fe_scale
    F = AF.max_thrust_n
    a2, a4 = travel_forces_n(w, fe, F)
    assert a2 > 0 and a4 > 0
    assert np.linalg.norm(a2 * w - fe) == pytest.approx(F, rel=1e-12)
    assert np.linalg.norm(-a4 * w - fe) == pytest.approx(F, rel=1e-12)
    # The paper's printed A (law of cosines) is the accelerating force A2 (erratum 3).
    assert float(printed_force_n(w, fe, F)) == pytest.approx(float(a2), rel=1e-9, abs=1e-9)


def test_leg_distances_add_up_and_speed_is_continuous():
    plan = plan_leg(AF, C, PAPER_EXPERIMENT.initial_m, PAPER_EXPERIMENT.destination_m, FE)
    assert float(plan.accel_distance_m + plan.brake_distance_m) == pytest.approx(
        float(plan.distance_m)
    )
    v_end_accel = float(plan.accel_force_n / AF.mass_kg * plan.stage_durations_s[1])
    v_start_brake = float(plan.brake_force_n / AF.mass_kg * plan.stage_durations_s[3])
    assert v_end_accel == pytest.approx(v_start_brake, rel=1e-12)
    assert np.all(np.diff(plan.switching_times_s) > 0)


def test_experiment_matches_an_independent_implementation():
    r = run_experiment()
    assert r.hover_rotor_speed_rad_s == pytest.approx(REF["v_hover_rad_s"], rel=1e-12)
    for j, t in enumerate(r.switching_times_s):
        assert t == pytest.approx(REF[f"tau_{j + 1}_s"], rel=1e-10)
    for s, e in enumerate(r.stage_energies_j):
        assert e == pytest.approx(REF[f"E_stage{s + 1}_J"], rel=1e-10)
    assert float(r.plan.travel_energy_j) == pytest.approx(REF["E_trav_J"], rel=1e-10)
    assert r.hover_energy_j == pytest.approx(REF["E_hov_J"], rel=1e-12)
    for k in range(1, 10):
        assert getattr(r.coefficients, f"c{k}") == pytest.approx(REF[f"c{k}"], rel=1e-12)
    p = r.plan
    for name, att in [("hover", p.hover_start), ("accel", p.accelerating), ("brake", p.braking)]:
        assert float(att.pitch_rad) == pytest.approx(REF[f"psi_p_{name}_rad"], abs=1e-12)
        assert float(att.roll_rad) == pytest.approx(REF[f"psi_r_{name}_rad"], abs=1e-12)


def test_vectorised_legs_equal_one_leg_at_a_time():
    rng = np.random.default_rng(7)
    ends = np.array(PAPER_EXPERIMENT.initial_m) + rng.uniform(-80, 80, size=(20, 3))
    speeds = rng.uniform(970, 1100, size=20)
    many = plan_leg(AF, C, PAPER_EXPERIMENT.initial_m, ends, FE, rotor_speed_rad_s=speeds)
    for i in range(20):
        one = plan_leg(AF, C, PAPER_EXPERIMENT.initial_m, ends[i], FE, rotor_speed_rad_s=speeds[i])
        np.testing.assert_allclose(many.switching_times_s[i], one.switching_times_s, rtol=1e-13)
        assert float(many.travel_energy_j[i]) == pytest.approx(
            float(one.travel_energy_j), rel=1e-13
        )


@settings(max_examples=300, deadline=None)
@given(
    vectors,
    vectors,
    st.tuples(*[st.floats(-6, 6)] * 3),
    st.floats(0.6, 1.0),
    st.booleans(),
    st.sampled_from([AF, replace(AF, inertia_x_kg_m2=AF.inertia_x_kg_m2 / 2)]),
)
def test_float_leg_planner_equals_plan_leg_stage_by_stage(start, end, wind, speed, same, af):
    """The online re-price plans legs in plain floats: the same five stage durations as
    plan_leg, the same errors (too little thrust for the wind, non-finite points)."""
    end = start if same else end
    fe = np.array([wind[0], wind[1], wind[2] - af.mass_kg * 9.81])
    v = speed * af.max_rotor_speed_rad_s
    try:
        expected = np.asarray(
            plan_leg(af, C, start, end, fe, rotor_speed_rad_s=v).stage_durations_s
        )
    except InfeasibleError as err:
        with pytest.raises(InfeasibleError) as got:
            leg_stage_durations_floats(af, tuple(start), tuple(end), tuple(fe), v)
        assert str(got.value) == str(err)
        return
    got = leg_stage_durations_floats(af, tuple(start), tuple(end), tuple(fe), v)
    # atol: an attitude change of ~0 goes through a square root, so a last-bit difference
    # between math's and numpy's atan2 shows as up to ~1e-8 s there
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-7)
    if same:
        assert got == (0.0, 0.0, 0.0, 0.0, 0.0)  # a zero-length leg takes no time


def test_float_leg_planner_rejects_a_nan_waypoint():
    with pytest.raises(InfeasibleError, match="finite"):
        leg_stage_durations_floats(AF, (0.0, 0.0, 0.0), (np.nan, 0.0, 0.0), tuple(FE), 1000.0)


def test_zero_length_leg_costs_nothing():
    plan = plan_leg(AF, C, [1.0, 2.0, 3.0], [1.0, 2.0, 3.0], FE)
    assert float(plan.travel_time_s) == 0.0
    assert float(plan.travel_energy_j) == 0.0


def test_rotor_speed_at_hover_speed_is_an_infeasible_leg():
    v_h = float(hover_rotor_speed_rad_s(AF, FE))
    with pytest.raises(InfeasibleError, match="hover speed"):
        plan_leg(AF, C, [0, 0, 0], [10, 0, 0], FE, rotor_speed_rad_s=v_h)
    with pytest.raises(InfeasibleError, match="hover speed"):
        plan_leg(AF, C, [0, 0, 0], [10, 0, 0], FE, rotor_speed_rad_s=[1000.0, v_h * 0.9])


def test_wind_beyond_the_maximum_thrust_cannot_be_held():
    with pytest.raises(InfeasibleError, match="maximum thrust"):
        hover_rotor_speed_rad_s(AF, [20.0, 0.0, -12.74])


def test_nan_waypoint_is_rejected_not_propagated():
    with pytest.raises(InfeasibleError, match="finite"):
        plan_leg(AF, C, [0, 0, 0], [np.nan, 0, 0], FE)


def test_as_printed_stage_time_is_the_peak_speed_in_disguise():
    # Erratum 2: sqrt(2 d A / m) has units of m/s; with A = A2 it equals the peak speed.
    p = plan_leg(
        AF, C, PAPER_EXPERIMENT.initial_m, PAPER_EXPERIMENT.destination_m, FE, variant="as_printed"
    )
    d, a = float(p.accel_distance_m), float(p.accel_force_n)
    assert float(p.stage_durations_s[1]) == pytest.approx(
        np.sqrt(2 * d * a / AF.mass_kg), rel=1e-12
    )
