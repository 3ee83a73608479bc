"""Six-stage travel between two waypoints (Mozaffari et al. Theorem 3, paper eqs. sub1-Es1).

A leg from w_I to w_D under a constant external force F_e is flown as:

    stage 1 (tau_0..tau_4)   attitude change: hover attitude -> accelerating attitude
    stage 2 (tau_4..tau_5)   all rotors at v: maximum acceleration along w_hat
    stage 3 (tau_5..tau_9)   attitude change: accelerating -> braking attitude
    stage 4 (tau_9..tau_10)  all rotors at v: maximum braking along w_hat
    stage 5 (tau_10..tau_14) attitude change: braking -> hover attitude at w_D
    stage 6 (t > tau_14)     hover at v_h

Each attitude stage is four bang-bang torque intervals (eqs. sub1-sub4: pitch
accelerate / decelerate, roll accelerate / decelerate) with rotor speeds a
permutation of (0, v/sqrt2, v/sqrt2, v); its duration is eq. tau4 with |dpsi|.

Corrected forms (MODEL_NOTES):
- erratum 2: stage 2/4 duration t_s = sqrt(2 d_s m / A_s);
- erratum 3: with R = sqrt(F^2 - |F_e|^2 sin^2 eta), A2 = R + |F_e| cos eta (accelerating)
  and A4 = R - |F_e| cos eta (braking); d2 = D A4/(A2+A4), d4 = D A2/(A2+A4);
- errata 4/5: attitudes are the exact inverse of the required thrust vectors
  u_hover = -F_e, u2 = A2 w_hat - F_e, u4 = -A4 w_hat - F_e;
- erratum 7: w_hat, eta come from the displacement w_D - w_I.

``variant="as_printed"`` uses the printed A for both stages (A_s = A, so d2 = d4 = D/2),
the printed sqrt(2 d A / m), Lemma 2 as printed (from the origin) for the flying attitude.
The paper gives no braking attitude: the as-printed variant takes the exact inverse of
u4 = -A w_hat - F_e for it (and of -F_e for hover), and says so here.

All functions broadcast over leading axes: points of shape (..., 3), speeds of shape (...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_energy.errors import InfeasibleError
from uav_energy.model.attitude import (
    Attitude,
    attitude_from_thrust,
    lemma2_as_printed,
    wrap_angle_rad,
)
from uav_energy.model.motor import MotorCoefficients, Variant, check_variant, steady_power_w
from uav_energy.model.params import AirframeParams

FloatArray = NDArray[np.float64]

SQRT2 = float(np.sqrt(2.0))
STAGE_COUNT = 5
SWITCHING_TIME_COUNT = 14


@dataclass(frozen=True)
class LegPlan:
    """The six-stage plan of one leg (or of an array of legs, broadcast together).

    Times in s, forces in N, energies in J. ``stage_durations_s[..., s-1]`` is stage s;
    ``switching_times_s[..., j-1]`` is tau_j (tau_0 = 0 is implied).
    """

    start_m: FloatArray
    end_m: FloatArray
    direction: FloatArray
    distance_m: FloatArray
    rotor_speed_rad_s: FloatArray
    max_thrust_n: FloatArray
    accel_force_n: FloatArray
    """A2: net force along w_hat in stage 2."""
    brake_force_n: FloatArray
    """A4: net braking force (against w_hat) in stage 4."""
    accel_distance_m: FloatArray
    brake_distance_m: FloatArray
    peak_speed_m_s: FloatArray
    hover_start: Attitude
    accelerating: Attitude
    braking: Attitude
    hover_end: Attitude
    interval_durations_s: FloatArray
    """The 14 intervals between consecutive switching times, shape (..., 14)."""
    stage_durations_s: FloatArray
    stage_power_w: FloatArray
    """Electrical power of the four motors in each of stages 1..5, shape (..., 5)."""
    stage_energies_j: FloatArray
    variant: Variant

    @property
    def switching_times_s(self) -> FloatArray:
        return np.cumsum(self.interval_durations_s, axis=-1)

    @property
    def travel_time_s(self) -> FloatArray:
        """tau_14: the time to fly the leg, from hover at w_I to hover at w_D."""
        return np.sum(self.interval_durations_s, axis=-1)

    @property
    def travel_energy_j(self) -> FloatArray:
        """E_trav = sum_{s=1..5} E_s (eq. Efl1)."""
        return np.sum(self.stage_energies_j, axis=-1)


def check_can_travel(
    rotor_speed_rad_s: FloatArray, max_thrust_n: FloatArray, external_force_n: FloatArray
) -> None:
    """A leg needs F = 4 rho v^2 > |F_e|, i.e. v above the hover speed; raise otherwise."""
    fe = np.broadcast_to(external_force_n, np.broadcast(max_thrust_n, external_force_n).shape)
    bad = ~np.isfinite(max_thrust_n) | ~np.isfinite(fe) | (max_thrust_n <= fe)
    if np.any(bad):
        idx = np.argwhere(np.atleast_1d(bad))[0]
        v = float(np.atleast_1d(np.broadcast_to(rotor_speed_rad_s, np.shape(bad)))[tuple(idx)])
        f = float(np.atleast_1d(fe)[tuple(idx)])
        thrust = float(np.atleast_1d(np.broadcast_to(max_thrust_n, np.shape(bad)))[tuple(idx)])
        raise _cannot_travel(v, thrust, f)


def _cannot_travel(v: float, thrust: float, fe_norm: float) -> InfeasibleError:
    return InfeasibleError(
        f"leg infeasible: rotor speed {v:.6g} rad/s gives a maximum thrust of {thrust:.6g} N, "
        f"not more than the external force |F_e| = {fe_norm:.6g} N (the rotor speed must exceed "
        "the hover speed sqrt(|F_e|/(4 rho))); raise the rotor speed or reduce the wind"
    )


def travel_forces_n(
    direction: ArrayLike, external_force: ArrayLike, max_thrust_n: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """(A2, A4): the largest net accelerating and braking forces along a unit direction.

    Erratum 3: R = sqrt(F^2 - |F_e|^2 sin^2 eta); A2 = R + |F_e| cos eta; A4 = R - |F_e| cos eta,
    which are the roots of |A w_hat - F_e| = F and |-A w_hat - F_e| = F.
    """
    w = np.asarray(direction, dtype=float)
    fe = np.asarray(external_force, dtype=float)
    F = np.asarray(max_thrust_n, dtype=float)
    along = np.sum(fe * w, axis=-1)  # |F_e| cos eta
    across_sq = np.maximum(np.sum(fe * fe, axis=-1) - along**2, 0.0)  # |F_e|^2 sin^2 eta
    r = np.sqrt(F**2 - across_sq)
    return r + along, r - along


def printed_force_n(
    direction: ArrayLike, external_force: ArrayLike, max_thrust_n: ArrayLike
) -> FloatArray:
    """The paper's A = [F^2 + |F_e|^2 + 2 F |F_e| cos(eta + asin(Gamma))]^(1/2), Gamma = |F_e| sin(eta)/F."""
    w = np.asarray(direction, dtype=float)
    fe = np.asarray(external_force, dtype=float)
    F = np.asarray(max_thrust_n, dtype=float)
    fe_norm = np.linalg.norm(fe, axis=-1)
    cos_eta = np.clip(np.sum(fe * w, axis=-1) / np.where(fe_norm > 0, fe_norm, 1.0), -1.0, 1.0)
    eta = np.arccos(cos_eta)
    gamma = np.clip(fe_norm * np.sin(eta) / F, -1.0, 1.0)
    return np.sqrt(F**2 + fe_norm**2 + 2.0 * F * fe_norm * np.cos(eta + np.arcsin(gamma)))


def attitude_stage_intervals_s(
    airframe: AirframeParams,
    rotor_speed_rad_s: ArrayLike,
    start: Attitude,
    end: Attitude,
) -> FloatArray:
    """The four bang-bang intervals of an attitude stage, shape (..., 4) (eqs. sub1-sub4, tau4).

    Pitch: sqrt(|dpsi_p| I_y / (d' rho)) * (2/v), half accelerating and half decelerating the
    rotation; then roll likewise with I_x. The sum is eq. tau4 with |dpsi|.
    """
    v = np.asarray(rotor_speed_rad_s, dtype=float)
    k = airframe.arm_length_m * airframe.lift_coefficient_n_s2_rad2
    d_pitch = np.abs(wrap_angle_rad(end.pitch_rad - start.pitch_rad))
    d_roll = np.abs(wrap_angle_rad(end.roll_rad - start.roll_rad))
    half_pitch = np.sqrt(d_pitch * airframe.inertia_y_kg_m2 / k) / v
    half_roll = np.sqrt(d_roll * airframe.inertia_x_kg_m2 / k) / v
    return np.stack([half_pitch, half_pitch, half_roll, half_roll], axis=-1)


def attitude_stage_power_w(coeffs: MotorCoefficients, rotor_speed_rad_s: ArrayLike) -> FloatArray:
    """Four motors at (0, v/sqrt2, v/sqrt2, v), a stopped rotor drawing nothing (eq. Es1):
    3 c1 + (1+sqrt2) c2 v + 2 c3 v^2 + (1+1/sqrt2) c4 v^3 + 1.5 c5 v^4."""
    v = np.asarray(rotor_speed_rad_s, dtype=float)
    return steady_power_w(coeffs, v) + 2.0 * steady_power_w(coeffs, v / SQRT2)


def plan_leg(
    airframe: AirframeParams,
    coeffs: MotorCoefficients,
    start_m: ArrayLike,
    end_m: ArrayLike,
    external_force: ArrayLike,
    rotor_speed_rad_s: ArrayLike | None = None,
    variant: Variant = "corrected",
) -> LegPlan:
    """Plan the six stages of the leg ``start_m -> end_m`` flown at ``rotor_speed_rad_s``
    (default: v_max) against ``external_force`` (F_e, gravity included).

    Raises :class:`InfeasibleError` if the rotor speed is at or below the hover speed.
    A zero-length leg takes no time and no energy.
    """
    check_variant(variant)
    start = np.asarray(start_m, dtype=float)
    end = np.asarray(end_m, dtype=float)
    fe = np.asarray(external_force, dtype=float)
    v = np.asarray(
        airframe.max_rotor_speed_rad_s if rotor_speed_rad_s is None else rotor_speed_rad_s,
        dtype=float,
    )
    if start.shape[-1:] != (3,) or end.shape[-1:] != (3,) or fe.shape[-1:] != (3,):
        raise InfeasibleError("leg points and external force must be 3-vectors (x, y, z)")
    F = 4.0 * airframe.lift_coefficient_n_s2_rad2 * v**2
    fe_norm = np.linalg.norm(fe, axis=-1)
    check_can_travel(v, F, fe_norm)
    if not (np.all(np.isfinite(start)) and np.all(np.isfinite(end))):
        raise InfeasibleError("leg points must be finite (got NaN or infinity in a waypoint)")

    disp = end - start
    distance = np.linalg.norm(disp, axis=-1)
    moving = distance > 0.0
    w_hat = disp / np.where(moving, distance, 1.0)[..., None]

    if variant == "corrected":
        a2, a4 = travel_forces_n(w_hat, fe, F)
        d2 = distance * a4 / (a2 + a4)
        d4 = distance * a2 / (a2 + a4)
        t2 = np.sqrt(2.0 * d2 * airframe.mass_kg / a2)
        t4 = np.sqrt(2.0 * d4 * airframe.mass_kg / a4)
    else:
        a2 = a4 = printed_force_n(w_hat, fe, F)
        d2 = d4 = distance / 2.0
        t2 = np.sqrt(2.0 * d2 * a2 / airframe.mass_kg)
        t4 = np.sqrt(2.0 * d4 * a4 / airframe.mass_kg)

    u2 = a2[..., None] * w_hat - fe
    u4 = -a4[..., None] * w_hat - fe
    hover = attitude_from_thrust(-fe)
    braking = attitude_from_thrust(u4)
    if variant == "corrected":
        accelerating = attitude_from_thrust(u2)
    else:
        accelerating = lemma2_as_printed(end, fe, a2, F)
    leg_shape = np.broadcast_shapes(hover.pitch_rad.shape, distance.shape)
    hover_start = Attitude(
        np.broadcast_to(hover.pitch_rad, leg_shape), np.broadcast_to(hover.roll_rad, leg_shape)
    )

    s1 = attitude_stage_intervals_s(airframe, v, hover_start, accelerating)
    s3 = attitude_stage_intervals_s(airframe, v, accelerating, braking)
    s5 = attitude_stage_intervals_s(airframe, v, braking, hover_start)
    shape = np.broadcast_shapes(s1.shape[:-1], t2.shape)
    intervals = np.concatenate(
        [
            np.broadcast_to(s1, (*shape, 4)),
            np.broadcast_to(t2, shape)[..., None],
            np.broadcast_to(s3, (*shape, 4)),
            np.broadcast_to(t4, shape)[..., None],
            np.broadcast_to(s5, (*shape, 4)),
        ],
        axis=-1,
    )
    intervals = np.where(np.broadcast_to(moving, shape)[..., None], intervals, 0.0)
    stage_durations = np.stack(
        [
            intervals[..., 0:4].sum(axis=-1),
            intervals[..., 4],
            intervals[..., 5:9].sum(axis=-1),
            intervals[..., 9],
            intervals[..., 10:14].sum(axis=-1),
        ],
        axis=-1,
    )
    p_att = attitude_stage_power_w(coeffs, v)
    p_full = 4.0 * steady_power_w(coeffs, v)
    stage_power = np.stack(np.broadcast_arrays(p_att, p_full, p_att, p_full, p_att), axis=-1)
    stage_power = np.broadcast_to(stage_power, stage_durations.shape)
    peak = np.sqrt(2.0 * a2 * d2 / airframe.mass_kg)
    return LegPlan(
        start_m=start,
        end_m=end,
        direction=w_hat,
        distance_m=distance,
        rotor_speed_rad_s=v,
        max_thrust_n=F,
        accel_force_n=a2,
        brake_force_n=a4,
        accel_distance_m=d2,
        brake_distance_m=d4,
        peak_speed_m_s=np.where(moving, peak, 0.0),
        hover_start=hover_start,
        accelerating=accelerating,
        braking=braking,
        hover_end=hover_start,
        interval_durations_s=intervals,
        stage_durations_s=stage_durations,
        stage_power_w=stage_power,
        stage_energies_j=stage_durations * stage_power,
        variant=variant,
    )


def leg_stage_durations_floats(
    airframe: AirframeParams,
    start_m: tuple[float, float, float],
    end_m: tuple[float, float, float],
    external_force: tuple[float, float, float],
    rotor_speed_rad_s: float,
) -> tuple[float, float, float, float, float]:
    """The five stage durations of :func:`plan_leg` (corrected forms) for one leg, in plain
    floats: the online re-price plans one or two legs from the vehicle each second, where
    plan_leg's array calls cost ~0.1 ms a leg. The same steps and formulas as plan_leg, in
    the same order (tests hold the two together to 1e-12; math's atan2 and hypot differ from
    numpy's in the last bit now and then); the same errors, and one more where plan_leg
    gives an infinite stage: a net accelerating or braking force that rounds to 0 (a rotor
    speed within rounding of the hover speed, along the external force)."""
    m = airframe.mass_kg
    v = rotor_speed_rad_s
    F = 4.0 * airframe.lift_coefficient_n_s2_rad2 * (v * v)  # numpy's v**2 is v * v
    fx, fy, fz = external_force
    fe_sq = fx * fx + fy * fy + fz * fz
    fe_norm = math.sqrt(fe_sq)
    if not (math.isfinite(F) and math.isfinite(fe_norm) and fe_norm < F):
        raise _cannot_travel(v, F, fe_norm)
    dx, dy, dz = end_m[0] - start_m[0], end_m[1] - start_m[1], end_m[2] - start_m[2]
    if not all(math.isfinite(x) for x in (*start_m, *end_m)):
        raise InfeasibleError("leg points must be finite (got NaN or infinity in a waypoint)")
    distance = math.sqrt(dx * dx + dy * dy + dz * dz)
    if not distance > 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    wx, wy, wz = dx / distance, dy / distance, dz / distance
    # erratum 3 (travel_forces_n)
    along = fx * wx + fy * wy + fz * wz
    r = math.sqrt(F * F - max(fe_sq - along * along, 0.0))
    a2, a4 = r + along, r - along
    if not (a2 > 0.0 and a4 > 0.0):
        # F within rounding of |F_e| along the leg: plan_leg's stage time is infinite
        raise InfeasibleError(
            f"leg infeasible: at rotor speed {v:.6g} rad/s the net force along the leg rounds "
            "to 0 N (the rotor speed is within rounding of the hover speed); raise the rotor "
            "speed or reduce the wind"
        )
    d2 = distance * a4 / (a2 + a4)
    d4 = distance * a2 / (a2 + a4)
    t2 = math.sqrt(2.0 * d2 * m / a2)
    t4 = math.sqrt(2.0 * d4 * m / a4)
    # errata 4/5: the exact inverse of the thrust vectors (attitude_from_thrust)
    hover = _attitude_floats(-fx, -fy, -fz)
    accelerating = _attitude_floats(a2 * wx - fx, a2 * wy - fy, a2 * wz - fz)
    braking = _attitude_floats(-a4 * wx - fx, -a4 * wy - fy, -a4 * wz - fz)
    k = airframe.arm_length_m * airframe.lift_coefficient_n_s2_rad2
    iy, ix = airframe.inertia_y_kg_m2, airframe.inertia_x_kg_m2

    def attitude_stage(a: tuple[float, float], b: tuple[float, float]) -> float:
        # attitude_stage_intervals_s: two half pitch intervals, then two half roll ones
        half_pitch = math.sqrt(abs(_wrap_float(b[0] - a[0])) * iy / k) / v
        half_roll = math.sqrt(abs(_wrap_float(b[1] - a[1])) * ix / k) / v
        return half_pitch + half_pitch + half_roll + half_roll

    return (
        attitude_stage(hover, accelerating),
        t2,
        attitude_stage(accelerating, braking),
        t4,
        attitude_stage(braking, hover),
    )


def _attitude_floats(ux: float, uy: float, uz: float) -> tuple[float, float]:
    """:func:`attitude_from_thrust` of one vector: (pitch, roll)."""
    return math.atan2(ux, uz), math.atan2(uy, math.hypot(ux, uz))


def _wrap_float(angle: float) -> float:
    """:func:`wrap_angle_rad` of one angle (Python's % is numpy's mod: floored)."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)
