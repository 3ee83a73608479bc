"""Hovering and communication (paper eqs. sub6, Ehv, and the E_comm integral).

To hold position against an external force F_e (gravity plus wind), the four rotors
spin at v_h = sqrt(|F_e| / (4 rho)) (eq. sub6), which is only possible while
|F_e| <= F = 4 rho v_max^2. Hovering for Delta seconds costs
E_hov = Delta * 4 * sum_{k=1..5} c_k v_h^(k-1) (eq. Ehv).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_energy.errors import InfeasibleError
from uav_energy.model.motor import MotorCoefficients, rotor_current_a, steady_power_w
from uav_energy.model.params import STANDARD_GRAVITY_M_S2, AirframeParams, CommParams, MotorParams

FloatArray = NDArray[np.float64]


def gravity_force_n(airframe: AirframeParams) -> FloatArray:
    """m g as a force vector in the paper's frame (z up): [0, 0, -m g]."""
    return np.array([0.0, 0.0, -airframe.mass_kg * STANDARD_GRAVITY_M_S2])


def external_force_n(
    airframe: AirframeParams, wind_force_n: ArrayLike = (0.0, 0.0, 0.0)
) -> FloatArray:
    """F_e = F_w + m g: the wind force plus gravity (Section V: F_w = F_e - m g)."""
    return np.asarray(wind_force_n, dtype=float) + gravity_force_n(airframe)


AIR_DENSITY_KG_M3 = 1.225


def wind_force_from_speed_n(airframe: AirframeParams, wind_velocity_m_s: ArrayLike) -> FloatArray:
    """Drag force of a wind blowing with velocity u (ENU, m/s): 0.5 rho_air C_d A |u| u."""
    u = np.asarray(wind_velocity_m_s, dtype=float)
    speed = np.linalg.norm(u, axis=-1, keepdims=True)
    return 0.5 * AIR_DENSITY_KG_M3 * airframe.drag_area_m2 * speed * u


def wind_speed_from_force_m_s(airframe: AirframeParams, wind_force: ArrayLike) -> FloatArray:
    """Inverse of :func:`wind_force_from_speed_n`: the wind velocity (m/s) giving F_w."""
    f = np.asarray(wind_force, dtype=float)
    mag = np.linalg.norm(f, axis=-1, keepdims=True)
    k = 0.5 * AIR_DENSITY_KG_M3 * airframe.drag_area_m2
    speed = np.sqrt(mag / k)
    return np.where(mag > 0, f / np.where(mag > 0, mag, 1.0) * speed, 0.0)


def hover_rotor_speed_rad_s(airframe: AirframeParams, external_force: ArrayLike) -> FloatArray:
    """v_h = sqrt(|F_e| / (4 rho)), eq. sub6; raises if the UAV cannot hold against F_e."""
    fe = np.linalg.norm(np.asarray(external_force, dtype=float), axis=-1)
    check_can_hold(airframe, fe)
    return np.sqrt(fe / (4.0 * airframe.lift_coefficient_n_s2_rad2))


def rotor_speed_for_thrust_rad_s(airframe: AirframeParams, thrust_n: float) -> float:
    """The speed at which four rotors give ``thrust_n`` together: sqrt(T / (4 rho)) (eq. sub6
    for a measured thrust: the thrust rung of the load ladder, T = m |a - g| along the body
    axis from the accelerometer). 0 for no thrust."""
    if not thrust_n > 0.0:
        return 0.0
    return math.sqrt(thrust_n / (4.0 * airframe.lift_coefficient_n_s2_rad2))


def check_can_hold(airframe: AirframeParams, external_force_magnitude_n: ArrayLike) -> None:
    """Raise :class:`InfeasibleError` where |F_e| exceeds the maximum thrust F."""
    fe = np.asarray(external_force_magnitude_n, dtype=float)
    F = airframe.max_thrust_n
    bad = ~np.isfinite(fe) | (fe > F)
    if np.any(bad):
        value = float(fe[bad].flat[0]) if fe.ndim else float(fe)
        raise InfeasibleError(
            f"external force |F_e| = {value:.6g} N exceeds the maximum thrust "
            f"F = 4 rho v_max^2 = {F:.6g} N: the UAV cannot hold its position "
            "(reduce the wind or the mass, or raise max_rotor_speed_rad_s)"
        )


def hover_power_w(
    coeffs: MotorCoefficients, airframe: AirframeParams, external_force: ArrayLike
) -> FloatArray:
    """Electrical power of the four motors while hovering: 4 P(v_h)."""
    return 4.0 * steady_power_w(coeffs, hover_rotor_speed_rad_s(airframe, external_force))


def hover_energy_j(
    coeffs: MotorCoefficients,
    airframe: AirframeParams,
    external_force: ArrayLike,
    duration_s: ArrayLike,
) -> FloatArray:
    """E_hov = Delta * 4 sum_k c_k v_h^(k-1) (eq. Ehv)."""
    return np.asarray(duration_s, dtype=float) * hover_power_w(coeffs, airframe, external_force)


def hover_current_a(
    motor: MotorParams, airframe: AirframeParams, external_force: ArrayLike
) -> FloatArray:
    """Sum of the four motor phase currents while hovering: 4 i(v_h)."""
    return 4.0 * rotor_current_a(motor, hover_rotor_speed_rad_s(airframe, external_force))


def comm_power_w(comm: CommParams, node_count: int) -> float:
    """P_U = sum_u P_u with the same power for each of ``node_count`` ground nodes."""
    return comm.power_per_node_w * node_count


def comm_energy_j(power_w: ArrayLike, duration_s: ArrayLike) -> FloatArray:
    """E_comm = integral of P_U dt, for a constant P_U over ``duration_s``."""
    return np.asarray(power_w, dtype=float) * np.asarray(duration_s, dtype=float)
