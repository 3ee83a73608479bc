"""Motor electrical model (paper eqs. DCmotor, current, energy2).

For one rotor at speed v (rad/s) with acceleration a = dv/dt (rad/s^2):

    i = (T_f + kappa_0 v^2 + D_f v + J a) / kappa_T      (eq. current)
    e = R i + kappa_E v                                  (eq. DCmotor)
    P = e i = sum_{k=0..4} c_{k+1} v^k + a (c6 + c7 a + c8 v + c9 v^2)   (eq. energy2)

A stopped rotor (v <= 0) draws no current: Coulomb friction T_f needs no drive
current at rest (MODEL_NOTES erratum 8). The rule holds here, in the polynomial
form and in every caller (six-stage attitude stages, online estimation).

Erratum 1: the paper prints c9 = (kappa_T/T_f) c6; expanding e i gives
c9 = (kappa_0/T_f) c6 = 2 R kappa_0 J / kappa_T^2. ``variant="as_printed"`` keeps the
printed value (about 5e5 times too large with Table I).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_energy.model.params import MotorParams

Variant = Literal["corrected", "as_printed"]
VARIANTS: tuple[Variant, ...] = ("corrected", "as_printed")

FloatArray = NDArray[np.float64]


def check_variant(variant: str) -> Variant:
    if variant not in VARIANTS:
        from uav_energy.errors import ParameterError

        raise ParameterError("variant", f"must be one of {', '.join(VARIANTS)}, got {variant!r}")
    return variant  # type: ignore[return-value,unused-ignore]


@dataclass(frozen=True)
class MotorCoefficients:
    """c1..c9 of eq. energy2, in W/(rad/s)^k and the matching acceleration units."""

    c1: float
    c2: float
    c3: float
    c4: float
    c5: float
    c6: float
    c7: float
    c8: float
    c9: float

    def as_tuple(self) -> tuple[float, ...]:
        return (self.c1, self.c2, self.c3, self.c4, self.c5, self.c6, self.c7, self.c8, self.c9)

    def as_dict(self) -> dict[str, float]:
        return {f"c{k + 1}": v for k, v in enumerate(self.as_tuple())}


def coefficients(motor: MotorParams, variant: Variant = "corrected") -> MotorCoefficients:
    """c1..c9 from the motor parameters (the paper's 'constants' block)."""
    check_variant(variant)
    R = motor.resistance_ohm
    kE = motor.back_emf_constant_v_s_rad
    kT = motor.torque_constant_n_m_a
    Tf = motor.friction_torque_n_m
    k0 = motor.drag_coefficient_n_m_s2_rad2
    Df = motor.viscous_damping_n_m_s_rad
    J = motor.rotor_inertia_kg_m2
    c1 = R * Tf**2 / kT**2
    c2 = (Tf / kT) * (kE + 2.0 * R * Df / kT)
    c3 = (Df / kT) * (R * Df / kT + kE) + 2.0 * R * Tf * k0 / kT**2
    c4 = (k0 / Tf) * c2
    c5 = (k0**2 / Tf**2) * c1
    c6 = (2.0 * J / Tf) * c1
    c7 = (J**2 / Tf**2) * c1
    c8 = (J / Tf) * c2
    c9 = (kT / Tf) * c6 if variant == "as_printed" else (k0 / Tf) * c6
    return MotorCoefficients(c1, c2, c3, c4, c5, c6, c7, c8, c9)


def _spinning(speed: FloatArray) -> NDArray[np.bool_]:
    return speed > 0.0


def rotor_current_a(
    motor: MotorParams, speed_rad_s: ArrayLike, accel_rad_s2: ArrayLike = 0.0
) -> FloatArray:
    """Phase current of one motor, eq. current; 0 for a stopped rotor (v <= 0)."""
    if isinstance(speed_rad_s, float | int) and isinstance(accel_rad_s2, float | int):
        return _rotor_current_scalar(motor, float(speed_rad_s), float(accel_rad_s2))  # type: ignore[return-value]
    v = np.asarray(speed_rad_s, dtype=float)
    a = np.asarray(accel_rad_s2, dtype=float)
    torque = (
        motor.friction_torque_n_m
        + motor.drag_coefficient_n_m_s2_rad2 * v**2
        + motor.viscous_damping_n_m_s_rad * v
        + motor.rotor_inertia_kg_m2 * a
    )
    return np.where(_spinning(v), torque / motor.torque_constant_n_m_a, 0.0)


def _rotor_current_scalar(motor: MotorParams, v: float, a: float) -> float:
    """The same eq. current in plain floats (the online per-sample path)."""
    if not v > 0.0:
        return 0.0
    torque = (
        motor.friction_torque_n_m
        + motor.drag_coefficient_n_m_s2_rad2 * v * v
        + motor.viscous_damping_n_m_s_rad * v
        + motor.rotor_inertia_kg_m2 * a
    )
    return torque / motor.torque_constant_n_m_a


CURRENT_RATIOS = ("friction", "viscous", "drag", "inertia")
"""The identifiable combinations of eq. current: T_f, D_f, kappa_0 and J over kappa_T."""


def current_ratios(motor: MotorParams) -> tuple[float, float, float, float]:
    """(T_f, D_f, kappa_0, J) / kappa_T: what a measured current can reveal of a motor
    (eq. current is linear in them; kappa_T alone sets no current)."""
    k_t = motor.torque_constant_n_m_a
    return (
        motor.friction_torque_n_m / k_t,
        motor.viscous_damping_n_m_s_rad / k_t,
        motor.drag_coefficient_n_m_s2_rad2 / k_t,
        motor.rotor_inertia_kg_m2 / k_t,
    )


def with_current_ratios(motor: MotorParams, ratios: Sequence[float]) -> MotorParams:
    """``motor`` whose T_f, D_f, kappa_0 and J give these :func:`current_ratios` (kappa_T
    kept). A ratio below 0 is held at 0: a torque that helps the rotor turn is not physical."""
    k_t = motor.torque_constant_n_m_a
    f, d, k0, j = (max(float(r), 0.0) * k_t for r in ratios)
    return replace(
        motor,
        friction_torque_n_m=f,
        viscous_damping_n_m_s_rad=d,
        drag_coefficient_n_m_s2_rad2=k0,
        rotor_inertia_kg_m2=j,
    )


def current_regressors(
    speed_rad_s: float, accel_rad_s2: float, spinning: bool = True
) -> tuple[float, float, float, float]:
    """The factors of :func:`current_ratios` in eq. current, as :func:`operating_points`
    computes it: i = (1, v, v^2, dv/dt) . ratios for a turning rotor, only the inertial
    part while it is ``spinning`` down to a stop (speed <= 0), nothing at rest."""
    if not spinning:
        return (0.0, 0.0, 0.0, 0.0)
    if not speed_rad_s > 0.0:
        return (0.0, 0.0, 0.0, accel_rad_s2)
    return (1.0, speed_rad_s, speed_rad_s * speed_rad_s, accel_rad_s2)


def rotor_inertial_current_a(motor: MotorParams, accel_rad_s2: ArrayLike) -> FloatArray:
    """The J dv/dt / kappa_T part of eq. current: what accelerating the rotor costs (negative
    while it decelerates under drive). ``rotor_current_a(v, a) = rotor_current_a(v, 0) +
    rotor_inertial_current_a(a)`` for a spinning rotor. Its time integral is J dv / kappa_T,
    a function of the speed change alone (MODEL_NOTES erratum 9)."""
    if isinstance(accel_rad_s2, float | int):
        return motor.rotor_inertia_kg_m2 * accel_rad_s2 / motor.torque_constant_n_m_a  # type: ignore[return-value]
    return (
        motor.rotor_inertia_kg_m2
        * np.asarray(accel_rad_s2, dtype=float)
        / motor.torque_constant_n_m_a
    )


def operating_points(
    motor: MotorParams,
    speeds_rad_s: Sequence[float],
    accels_rad_s2: Sequence[float],
    spinning: Sequence[bool],
) -> tuple[list[float], list[float]]:
    """(phase current, terminal voltage) of each motor, as lists of floats (the online
    per-sample path): the steady eq. current at the speed plus the inertial part, which also
    applies to a rotor still ``spinning`` down to a stop (speed <= 0); eq. DCmotor for the
    voltage; (0, 0) for a rotor at rest."""
    inertia, k_t = motor.rotor_inertia_kg_m2, motor.torque_constant_n_m_a
    r, k_e = motor.resistance_ohm, motor.back_emf_constant_v_s_rad
    currents, volts = [], []
    for v, a, on in zip(speeds_rad_s, accels_rad_s2, spinning, strict=True):
        if not on:
            currents.append(0.0)
            volts.append(0.0)
            continue
        # rotor_inertial_current_a and terminal_voltage_v written out: calling them costs
        # ~10% of the monitor's per-sample time (tests hold this to them)
        current = _rotor_current_scalar(motor, v, 0.0) + inertia * a / k_t
        currents.append(current)
        volts.append(r * current + k_e * v)
    return currents, volts


def terminal_voltage_v(
    motor: MotorParams, speed_rad_s: ArrayLike, current_a: ArrayLike
) -> FloatArray:
    """Eq. DCmotor for a given current: e = R i + kappa_E v."""
    if isinstance(speed_rad_s, float | int) and isinstance(current_a, float | int):
        return motor.resistance_ohm * current_a + motor.back_emf_constant_v_s_rad * speed_rad_s  # type: ignore[return-value]
    v = np.asarray(speed_rad_s, dtype=float)
    return (
        motor.resistance_ohm * np.asarray(current_a, dtype=float)
        + motor.back_emf_constant_v_s_rad * v
    )


def steady_speed_rad_s(motor: MotorParams, terminal_v: float) -> float:
    """The rotor speed a terminal voltage holds steady (eqs. DCmotor and current with
    dv/dt = 0): the positive root of

        (R kappa_0 / kappa_T) v^2 + (R D_f / kappa_T + kappa_E) v + R T_f / kappa_T - e = 0;

    0 when ``terminal_v`` cannot overcome the friction torque (the rotor stays at rest). An
    ESC's duty d on a supply V applies about e = d V (the motor-command rung)."""
    r, k_t = motor.resistance_ohm, motor.torque_constant_n_m_a
    a = r * motor.drag_coefficient_n_m_s2_rad2 / k_t
    b = r * motor.viscous_damping_n_m_s_rad / k_t + motor.back_emf_constant_v_s_rad
    c = r * motor.friction_torque_n_m / k_t - terminal_v
    if not c < 0.0:
        return 0.0
    if a <= 0.0:
        return -c / b
    # the root that stays finite as a -> 0 (no cancellation): 2|c| / (b + sqrt(b^2 - 4ac))
    return -2.0 * c / (b + (b * b - 4.0 * a * c) ** 0.5)


def rotor_voltage_v(
    motor: MotorParams, speed_rad_s: ArrayLike, accel_rad_s2: ArrayLike = 0.0
) -> FloatArray:
    """Terminal voltage of one motor, eq. DCmotor: e = R i + kappa_E v (0 when stopped)."""
    v = np.asarray(speed_rad_s, dtype=float)
    i = rotor_current_a(motor, v, accel_rad_s2)
    return np.where(_spinning(v), terminal_voltage_v(motor, v, i), 0.0)


def rotor_power_w(
    motor: MotorParams, speed_rad_s: ArrayLike, accel_rad_s2: ArrayLike = 0.0
) -> FloatArray:
    """Electrical power e i of one motor, computed directly from eqs. DCmotor and current."""
    i = rotor_current_a(motor, speed_rad_s, accel_rad_s2)
    e = rotor_voltage_v(motor, speed_rad_s, accel_rad_s2)
    return e * i


def rotor_power_poly_w(
    coeffs: MotorCoefficients, speed_rad_s: ArrayLike, accel_rad_s2: ArrayLike = 0.0
) -> FloatArray:
    """Electrical power of one motor from the c1..c9 polynomial (integrand of eq. energy2).

    Equal to :func:`rotor_power_w` for the corrected coefficients; 0 for a stopped rotor.
    """
    v = np.asarray(speed_rad_s, dtype=float)
    a = np.asarray(accel_rad_s2, dtype=float)
    c1, c2, c3, c4, c5, c6, c7, c8, c9 = coeffs.as_tuple()
    steady = c1 + v * (c2 + v * (c3 + v * (c4 + v * c5)))
    transient = a * (c6 + c7 * a + c8 * v + c9 * v**2)
    return np.where(_spinning(v), steady + transient, 0.0)


def steady_power_w(coeffs: MotorCoefficients, speed_rad_s: ArrayLike) -> FloatArray:
    """sum_{k=1..5} c_k v^{k-1}: one rotor's power at constant speed (0 when stopped)."""
    return rotor_power_poly_w(coeffs, speed_rad_s, 0.0)
