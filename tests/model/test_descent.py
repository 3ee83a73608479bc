"""The unpowered descent: the closed-form coast-down solves the undriven rotor's equation and
draws no current; the fall agrees with an independent integration and ends on the ground."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from uav_energy.model.descent import (
    UnpoweredDescent,
    coast_down_accel_rad_s2,
    coast_down_speed_rad_s,
    coast_down_time_s,
)
from uav_energy.model.hover import AIR_DENSITY_KG_M3
from uav_energy.model.motor import rotor_current_a
from uav_energy.model.params import PHANTOM2_E300, STANDARD_GRAVITY_M_S2

M = PHANTOM2_E300.motor
A = PHANTOM2_E300.airframe
MOTORS = {
    "table I (two real roots)": M,
    "no drag torque": replace(M, drag_coefficient_n_m_s2_rad2=0.0),
    "friction only": replace(M, drag_coefficient_n_m_s2_rad2=0.0, viscous_damping_n_m_s_rad=0.0),
    "complex roots": replace(M, drag_coefficient_n_m_s2_rad2=1e-6),
    "no viscous damping": replace(M, viscous_damping_n_m_s_rad=0.0),
    "double root": replace(M, drag_coefficient_n_m_s2_rad2=0.0002**2 / (4 * 0.04)),
}


def _ode_speed(motor, v0, t):
    def rhs(_t, y):
        return [coast_down_accel_rad_s2(motor, y[0])]

    def stopped(_t, y):
        return y[0]

    stopped.terminal = True
    sol = solve_ivp(rhs, (0, 10), [v0], events=stopped, rtol=1e-12, atol=1e-9, dense_output=True)
    t_stop = sol.t_events[0][0]
    return t_stop, [float(sol.sol(x)[0]) if x < t_stop else 0.0 for x in t]


@pytest.mark.parametrize("name", sorted(MOTORS))
def test_the_closed_form_coast_down_solves_the_undriven_rotor_equation(name):
    motor = MOTORS[name]
    v0 = 917.0
    t_stop, want = _ode_speed(motor, v0, np.linspace(0, 0.6, 25))
    assert coast_down_time_s(motor, v0) == pytest.approx(t_stop, rel=1e-7)
    got = [coast_down_speed_rad_s(motor, v0, x) for x in np.linspace(0, 0.6, 25)]
    np.testing.assert_allclose(got, want, rtol=1e-7, atol=1e-5)


@pytest.mark.parametrize("name", sorted(MOTORS))
def test_a_coasting_rotor_draws_no_current(name):
    motor = MOTORS[name]
    for t in np.linspace(0, coast_down_time_s(motor, 1047.0), 12)[:-1]:
        v = coast_down_speed_rad_s(motor, 1047.0, t)
        i = float(rotor_current_a(motor, v, coast_down_accel_rad_s2(motor, v)))
        assert i == pytest.approx(0.0, abs=1e-12)


def test_a_stopped_or_massless_rotor_stays_stopped():
    assert coast_down_speed_rad_s(M, 0.0, 1.0) == 0.0
    massless = replace(M, rotor_inertia_kg_m2=0.0)
    assert coast_down_time_s(massless, 900.0) == 0.0
    assert coast_down_speed_rad_s(massless, 900.0, 1e-9) == 0.0


@pytest.mark.parametrize(
    ("height", "climb", "speeds"),
    [(40.0, 0.0, [917.0] * 4), (40.0, 3.0, [1047.0] * 4), (2.0, -1.0, [900.0, 0, 900.0, 0])],
)
def test_the_fall_agrees_with_an_independent_integration(height, climb, speeds):
    d = UnpoweredDescent(A, M, height, climb, speeds)
    k = 0.5 * AIR_DENSITY_KG_M3 * A.drag_area_m2 / A.mass_kg

    def rhs(t, y):
        thrust = A.lift_coefficient_n_s2_rad2 * sum(
            coast_down_speed_rad_s(M, v, t) ** 2 for v in speeds
        )
        return [y[1], thrust / A.mass_kg - STANDARD_GRAVITY_M_S2 - k * abs(y[1]) * y[1]]

    def ground(_t, y):
        return y[0]

    ground.terminal = True
    sol = solve_ivp(
        rhs, (0, 60), [height, climb], events=ground, rtol=1e-11, atol=1e-11, max_step=1e-3
    )
    assert d.landing_time_s == pytest.approx(sol.t_events[0][0], rel=1e-6)
    assert d.impact_speed_m_s == pytest.approx(abs(sol.y_events[0][0][1]), rel=1e-5)
    mid = 0.5 * d.landing_time_s
    s = d.state(mid)
    z = solve_ivp(rhs, (0, mid), [height, climb], rtol=1e-11, atol=1e-11, max_step=1e-3).y[0][-1]
    assert s.height_m == pytest.approx(z, rel=1e-6) and not s.on_ground
    after = d.state(d.landing_time_s + 1.0)
    assert after.on_ground and after.height_m == 0.0 and after.vertical_speed_m_s == 0.0
    assert d.disarm_time_s == max(d.landing_time_s, d.stop_time_s)


def test_from_forty_metres_of_hover_the_table_one_vehicle_falls_at_about_fourteen_m_s():
    d = UnpoweredDescent(A, M, 40.0, 0.0, [917.0] * 4)  # v_h in the survey's wind
    assert d.stop_time_s == pytest.approx(0.35, abs=0.01)
    assert d.landing_time_s == pytest.approx(3.86, abs=0.02)
    assert d.impact_speed_m_s == pytest.approx(14.3, abs=0.1)
    assert d.state(d.stop_time_s).rotor_speeds_rad_s == (0.0,) * 4


def test_a_vehicle_on_the_ground_is_down_at_once():
    d = UnpoweredDescent(A, M, 0.0, 0.0, [500.0] * 4)
    assert d.landing_time_s == 0.0 and d.state(0.0).on_ground
    assert d.disarm_time_s == d.stop_time_s > 0  # it disarms when its rotors have stopped
