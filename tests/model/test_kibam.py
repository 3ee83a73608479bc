"""KiBaM: closed form against the ODE, charge conservation, linearity in the current, empty time."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_energy.errors import InfeasibleError
from uav_energy.model.kibam import (
    CurrentSegment,
    KibamState,
    advance,
    consumed_fraction,
    profile_states,
    run_profile,
    time_to_empty_profile_s,
    time_to_empty_s,
    wells,
    wells_ode,
)
from uav_energy.model.params import PHANTOM2_E300, BatteryParams

BATTERY = PHANTOM2_E300.battery

batteries = st.builds(
    BatteryParams,
    capacity_as=st.floats(1000.0, 100000.0),
    splitting_factor=st.floats(0.05, 0.95),
    rate_constant_per_s=st.floats(1e-7, 1e-3),
)


@st.composite
def states(draw, battery):
    soc = draw(st.floats(0.2, 1.0))
    tilt = draw(st.floats(0.5, 1.5))
    full = KibamState.full(battery, soc)
    return KibamState(full.available_charge_as * tilt, full.bound_charge_as)


@settings(max_examples=150, deadline=None)
@given(st.data(), batteries, st.floats(-150.0, 50.0), st.floats(0.5, 3000.0))
def test_closed_form_matches_the_ode(data, battery, current, duration):
    state = data.draw(states(battery))
    closed = advance(battery, state, current, duration)
    ode = wells_ode(battery, state, current, duration)
    scale = state.total_charge_as
    assert closed.available_charge_as == pytest.approx(
        ode.available_charge_as, rel=1e-6, abs=1e-6 * scale
    )
    assert closed.bound_charge_as == pytest.approx(ode.bound_charge_as, rel=1e-6, abs=1e-6 * scale)


@settings(max_examples=200, deadline=None)
@given(st.data(), batteries, st.floats(-200.0, 200.0), st.floats(0.0, 1e5))
def test_charge_is_conserved(data, battery, current, duration):
    state = data.draw(states(battery))
    after = advance(battery, state, current, duration)
    expected = state.total_charge_as + current * duration
    assert after.total_charge_as == pytest.approx(
        expected, rel=1e-12, abs=1e-9 * abs(expected) + 1e-9
    )


@settings(max_examples=100, deadline=None)
@given(st.data(), batteries, st.floats(0.0, 200.0), st.floats(0.0, 1e5))
def test_charging_and_discharging_are_mirror_images_about_rest(data, battery, current, duration):
    state = data.draw(states(battery))
    y1c, y2c = wells(battery, state.available_charge_as, state.bound_charge_as, current, duration)
    y1d, y2d = wells(battery, state.available_charge_as, state.bound_charge_as, -current, duration)
    y1r, y2r = wells(battery, state.available_charge_as, state.bound_charge_as, 0.0, duration)
    scale = state.total_charge_as + current * duration
    assert float(y1c + y1d) == pytest.approx(2 * float(y1r), abs=1e-9 * scale)
    assert float(y2c + y2d) == pytest.approx(2 * float(y2r), abs=1e-9 * scale)


def test_no_flow_between_wells_is_exact_when_k_is_zero():
    b = replace(BATTERY, rate_constant_per_s=0.0)
    s = KibamState.full(b)
    after = advance(b, s, -100.0, 60.0)
    assert after.available_charge_as == pytest.approx(s.available_charge_as - 6000.0, abs=1e-9)
    assert after.bound_charge_as == pytest.approx(s.bound_charge_as, abs=1e-9)


def test_equilibrium_at_rest_stays_put():
    s = KibamState.full(BATTERY, 0.6)
    after = advance(BATTERY, s, 0.0, 1e6)
    assert after.available_charge_as == pytest.approx(s.available_charge_as, rel=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.data(), batteries, st.floats(1.0, 300.0))
def test_time_to_empty_is_where_y1_reaches_zero(data, battery, current):
    state = data.draw(states(battery))
    t = time_to_empty_s(battery, state, -current)
    assert 0 < t <= state.total_charge_as / current + 1e-9
    at = advance(battery, state, -current, t)
    assert abs(at.available_charge_as) <= 1e-6 * state.total_charge_as
    before = advance(battery, state, -current, 0.999 * t)
    assert before.available_charge_as > 0


def test_time_to_empty_agrees_with_the_ode_event():
    from scipy.integrate import solve_ivp

    s = KibamState.full(BATTERY)
    w, kf, current = BATTERY.splitting_factor, BATTERY.rate_constant_per_s, -100.0

    def rhs(_t, y):
        flow = kf * (y[1] / (1 - w) - y[0] / w)
        return [current + flow, -flow]

    def empty(_t, y):
        return y[0]

    empty.terminal = True
    sol = solve_ivp(
        rhs,
        (0, 1e4),
        [s.available_charge_as, s.bound_charge_as],
        events=empty,
        rtol=1e-12,
        atol=1e-9,
        method="DOP853",
    )
    assert time_to_empty_s(BATTERY, s, current) == pytest.approx(sol.t_events[0][0], rel=1e-9)


def test_bound_charge_remains_when_the_pack_is_empty():
    s = KibamState.full(BATTERY)
    t = time_to_empty_s(BATTERY, s, -100.0)
    at = advance(BATTERY, s, -100.0, t)
    assert at.bound_charge_as > 0.15 * BATTERY.capacity_as
    assert t < s.total_charge_as / 100.0


def test_reserve_shortens_the_time_and_charging_never_empties():
    s = KibamState.full(BATTERY)
    assert time_to_empty_s(BATTERY, s, -50.0, reserve_as=3600.0) < time_to_empty_s(
        BATTERY, s, -50.0
    )
    assert time_to_empty_s(BATTERY, s, 10.0) == math.inf
    assert time_to_empty_s(BATTERY, KibamState(0.0, 5000.0), -1.0) == 0.0


def test_at_rest_y1_above_equilibrium_can_relax_below_a_reserve():
    s = KibamState(available_charge_as=1000.0, bound_charge_as=0.0)
    t = time_to_empty_s(BATTERY, s, 0.0, reserve_as=900.0)
    assert math.isfinite(t)
    assert advance(BATTERY, s, 0.0, t).available_charge_as == pytest.approx(900.0, rel=1e-9)


def test_piecewise_profile_empties_in_the_right_segment():
    s = KibamState.full(BATTERY)
    profile = [
        CurrentSegment(-100.0, 100.0),
        CurrentSegment(10.0, 50.0),
        CurrentSegment(-200.0, 1e4),
    ]
    t = time_to_empty_profile_s(BATTERY, s, profile)
    assert 150.0 < t < 150.0 + 1e4
    mid = advance(BATTERY, advance(BATTERY, s, -100.0, 100.0), 10.0, 50.0)
    assert t - 150.0 == pytest.approx(time_to_empty_s(BATTERY, mid, -200.0), rel=1e-12)


def test_gamma_at_constant_current_is_i_delta_over_b():
    s = KibamState.full(BATTERY)
    after = advance(BATTERY, s, -102.0, 20.0)
    assert consumed_fraction(s, after) == pytest.approx(
        102.0 * 20.0 / BATTERY.capacity_as, rel=1e-12
    )


def test_vectorised_wells_equal_scalar_steps():
    currents = np.linspace(-100, 20, 7)
    s = KibamState.full(BATTERY)
    y1, _ = wells(BATTERY, s.available_charge_as, s.bound_charge_as, currents, 123.0)
    for c, v in zip(currents, y1, strict=True):
        assert advance(BATTERY, s, float(c), 123.0).available_charge_as == pytest.approx(
            float(v), rel=1e-15
        )


@pytest.mark.parametrize("bad", [(-1.0, 10.0), (math.nan, 10.0), (10.0, math.inf)])
def test_bad_step_raises_the_projects_error(bad):
    duration, current = bad
    with pytest.raises(InfeasibleError):
        advance(BATTERY, KibamState.full(BATTERY), current, duration)


def test_a_vanishing_discharge_gives_an_infinite_time_not_a_solver_failure():
    # found by the pack property test: a denormal load made Brent's bracket overflow
    from uav_energy.model.kibam import KibamState, time_to_empty_s
    from uav_energy.model.params import PHANTOM2_E300

    b = PHANTOM2_E300.battery
    for current in (-2.2250738585e-313, -1e-300, -1e-9):
        assert time_to_empty_s(b, KibamState.full(b), current) == math.inf
    assert time_to_empty_s(b, KibamState.full(b), -1e-3) < math.inf


@settings(max_examples=150, deadline=None)
@given(
    st.data(),
    batteries,
    st.lists(st.tuples(st.floats(-150.0, 50.0), st.floats(0.0, 400.0)), min_size=1, max_size=60),
)
def test_profile_states_at_once_equal_the_segment_by_segment_steps(data, battery, profile):
    """The vectorised profile (the z = y1 - omega y form) gives the states that stepping
    the closed form segment by segment gives, whenever it takes the profile."""
    state = data.draw(states(battery))
    currents, durations = zip(*profile, strict=True)
    got = profile_states(battery, state, currents, durations)
    flow = battery.rate_constant_per_s / (battery.splitting_factor * (1 - battery.splitting_factor))
    if flow * sum(durations) > 20.0:
        assert got is None  # beyond its range it declines instead of losing digits
        return
    assert got is not None
    steps = run_profile(battery, state, [CurrentSegment(i, d) for i, d in profile])
    scale = battery.capacity_as + sum(abs(i) * d for i, d in profile)
    np.testing.assert_allclose(got[0], [s.available_charge_as for s in steps], atol=1e-9 * scale)
    np.testing.assert_allclose(got[1], [s.bound_charge_as for s in steps], atol=1e-9 * scale)


@settings(max_examples=400, deadline=None)
@given(st.data(), batteries, st.floats(1.0, 300.0), st.floats(0.0, 0.5))
def test_time_to_empty_is_the_closed_forms_root_to_a_nanosecond(
    data, battery, current, reserve_fraction
):
    """The discharge root (Newton, which stops once its own error estimate is within the
    tolerance) against brentq on the closed form at 1e-13 s: within the stated tolerance,
    1e-9 s + 4e-16 t (plus brentq's own 1e-13 s + 8.9e-16 t). (A near-tangential root, where
    |y1'|/|y1''| < 1e-8 s, is beyond this: float noise there exceeds 1e-9 s anyway.)"""
    from scipy.optimize import brentq

    from uav_energy.model.kibam import flow_rate_per_s, wells_scalar

    state = data.draw(states(battery))
    y1, y2 = state.available_charge_as, state.bound_charge_as
    reserve = reserve_fraction * y1
    t = time_to_empty_s(battery, state, -current, reserve_as=reserve)
    w, k = battery.splitting_factor, flow_rate_per_s(battery)

    def excess(x: float) -> float:
        return wells_scalar(w, k, y1, y2, -current, x)[0] - reserve

    hi = (y1 + y2 - reserve) / current
    want = brentq(excess, 0.0, hi, xtol=1e-13, rtol=4 * np.finfo(float).eps, maxiter=500)
    assert abs(t - want) <= 1e-9 + 1e-13 + (4e-16 + 8.9e-16) * want
