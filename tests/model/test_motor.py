"""Motor electrical model: the c1..c9 polynomial is e*i expanded; stopped rotors draw nothing."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_energy.errors import ParameterError
from uav_energy.model.motor import (
    coefficients,
    operating_points,
    rotor_current_a,
    rotor_inertial_current_a,
    rotor_power_poly_w,
    rotor_power_w,
    rotor_voltage_v,
    terminal_voltage_v,
)
from uav_energy.model.params import PHANTOM2_E300, MotorParams

MOTOR = PHANTOM2_E300.motor

motors = st.builds(
    MotorParams,
    resistance_ohm=st.floats(0.01, 2.0),
    back_emf_constant_v_s_rad=st.floats(1e-3, 0.1),
    torque_constant_n_m_a=st.floats(1e-3, 0.1),
    friction_torque_n_m=st.floats(1e-4, 0.2),
    drag_coefficient_n_m_s2_rad2=st.floats(0.0, 1e-6),
    viscous_damping_n_m_s_rad=st.floats(0.0, 1e-3),
    rotor_inertia_kg_m2=st.floats(0.0, 1e-3),
)


@settings(max_examples=300, deadline=None)
@given(motors, st.floats(1e-3, 3000.0), st.floats(-2e5, 2e5))
def test_polynomial_equals_voltage_times_current(motor, speed, accel):
    direct = float(rotor_power_w(motor, speed, accel))
    poly = float(rotor_power_poly_w(coefficients(motor), speed, accel))
    i = float(rotor_current_a(motor, speed, accel))
    scale = (
        abs(motor.resistance_ohm * i * i) + abs(motor.back_emf_constant_v_s_rad * speed * i) + 1e-12
    )
    assert poly == pytest.approx(direct, abs=1e-10 * scale)


def test_printed_c9_is_kappa_t_over_kappa_0_times_the_corrected_one():
    ratio = coefficients(MOTOR, "as_printed").c9 / coefficients(MOTOR).c9
    assert ratio == pytest.approx(
        MOTOR.torque_constant_n_m_a / MOTOR.drag_coefficient_n_m_s2_rad2, rel=1e-12
    )
    assert 4e5 < ratio < 6e5  # the notes' "about 5e5 times too large"


def test_printed_c9_breaks_the_expansion_when_the_rotor_accelerates():
    v, a = 900.0, 5000.0
    printed = float(rotor_power_poly_w(coefficients(MOTOR, "as_printed"), v, a))
    assert abs(printed - float(rotor_power_w(MOTOR, v, a))) > 1e3


@pytest.mark.parametrize("speed", [0.0, -10.0])
def test_stopped_rotor_draws_no_current_voltage_or_power(speed):
    assert float(rotor_current_a(MOTOR, speed, 1000.0)) == 0.0
    assert float(rotor_voltage_v(MOTOR, speed)) == 0.0
    assert float(rotor_power_poly_w(coefficients(MOTOR), speed, 1000.0)) == 0.0


def test_vectorised_equals_scalar_calls():
    rng = np.random.default_rng(1)
    v = rng.uniform(0, 1200, size=(50, 4))
    a = rng.normal(0, 1e3, size=(50, 4))
    vec = rotor_current_a(MOTOR, v, a)
    loop = np.array(
        [[float(rotor_current_a(MOTOR, v[i, j], a[i, j])) for j in range(4)] for i in range(50)]
    )
    np.testing.assert_allclose(vec, loop, rtol=1e-14, atol=0)


def test_hover_rotor_voltage_exceeds_the_pack_as_the_notes_state():
    e = float(rotor_voltage_v(MOTOR, 956.26))
    assert e == pytest.approx(14.78, abs=0.01)
    assert e > PHANTOM2_E300.battery.nominal_voltage_v


def test_unknown_variant_is_the_projects_error():
    with pytest.raises(ParameterError, match="variant"):
        coefficients(MOTOR, "fixed")  # type: ignore[arg-type]


@settings(max_examples=300, deadline=None)
@given(
    motors,
    st.lists(
        st.tuples(st.floats(0.0, 3000.0), st.floats(-2e5, 2e5), st.booleans()),
        min_size=4,
        max_size=4,
    ),
)
def test_operating_points_are_the_array_model_motor_by_motor(motor, rotors):
    """The monitor's per-sample operating points (written out in floats) equal eq. current
    and eq. DCmotor of the array functions; a rotor spinning down to a stop draws its
    inertial current only, one at rest nothing."""
    speeds = [v for v, _, _ in rotors]
    accels = [a for _, a, _ in rotors]
    spinning = [on or v > 0.0 for v, _, on in rotors]
    currents, volts = operating_points(motor, speeds, accels, spinning)
    for v, a, on, i, e in zip(speeds, accels, spinning, currents, volts, strict=True):
        if not on:
            assert (i, e) == (0.0, 0.0)
            continue
        expected = (
            float(rotor_current_a(motor, np.float64(v), np.float64(a)))
            if v > 0.0
            else float(rotor_inertial_current_a(motor, np.float64(a)))
        )
        assert i == pytest.approx(expected, rel=1e-12, abs=1e-12)
        assert e == pytest.approx(
            float(terminal_voltage_v(motor, np.float64(v), np.float64(i))), rel=1e-12, abs=1e-12
        )
