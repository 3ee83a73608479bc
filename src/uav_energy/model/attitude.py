"""Attitude (pitch, roll) of a quadrotor from the thrust it must produce (Lemma 2).

Convention (the paper's): with yaw 0, a thrust of magnitude |u| at pitch psi_p and
roll psi_r points along

    u / |u| = (cos psi_r sin psi_p, sin psi_r, cos psi_r cos psi_p).

psi_p is the rotation about the body y axis, psi_r about the (pitched) x axis.

Corrected (MODEL_NOTES errata 4 and 5): the exact inverse of that direction,
psi_p = atan2(u_x, u_z), psi_r = asin(u_y/|u|). The paper's Lemma 2 instead gives
psi_p as the *tilt* (polar angle) of the thrust, and psi_r = atan(tan beta sin psi_p)
with beta = phi_D - asin(...), whose sign is wrong; :func:`lemma2_as_printed` keeps
that form literally for the ``as_printed`` variant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_energy.errors import InfeasibleError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Attitude:
    """Pitch and roll in radians (arrays broadcast like the thrust vectors given)."""

    pitch_rad: FloatArray
    roll_rad: FloatArray


def attitude_from_thrust(thrust_n: ArrayLike) -> Attitude:
    """Exact inverse of the thrust direction: psi_p = atan2(u_x, u_z), psi_r = asin(u_y/|u|).

    ``thrust_n`` has shape (..., 3). A zero thrust (free fall) gives a level attitude.
    """
    u = np.asarray(thrust_n, dtype=float)
    pitch = np.arctan2(u[..., 0], u[..., 2])
    # asin(u_y/|u|) written as atan2: the same angle, well conditioned near +/-90 deg.
    roll = np.arctan2(u[..., 1], np.hypot(u[..., 0], u[..., 2]))
    return Attitude(pitch, roll)


def thrust_direction(attitude: Attitude) -> FloatArray:
    """Unit thrust direction of an attitude (the forward map that the inverse undoes)."""
    p, r = np.asarray(attitude.pitch_rad), np.asarray(attitude.roll_rad)
    return np.stack([np.cos(r) * np.sin(p), np.sin(r), np.cos(r) * np.cos(p)], axis=-1)


def wrap_angle_rad(angle: ArrayLike) -> FloatArray:
    """An angle difference mapped into (-pi, pi]."""
    a = np.asarray(angle, dtype=float)
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def _domain(name: str, x: FloatArray) -> FloatArray:
    """Arguments of acos/asin in the printed formulas must lie in [-1, 1]; say so if not."""
    bad = ~np.isfinite(x) | (np.abs(x) > 1.0 + 1e-12)
    if np.any(bad):
        value = float(np.asarray(x)[bad].flat[0])
        raise InfeasibleError(
            f"as-printed Lemma 2: argument of {name} is {value:.6g}, outside [-1, 1]; "
            "the printed formula has no solution for this leg (use variant 'corrected')"
        )
    return np.clip(x, -1.0, 1.0)


def lemma2_as_printed(
    destination_m: ArrayLike,
    external_force_n: ArrayLike,
    force_toward_destination_n: ArrayLike,
    max_thrust_n: ArrayLike,
) -> Attitude:
    """The flying attitude exactly as the paper prints Lemma 2 (eqs. attitude_D, attitude_D2).

    Geometry from the origin, as printed (erratum 7): theta_D = acos(z_D/|w_D|),
    phi_D = atan(y_D/x_D), phi_e = atan(F_ey/F_ex) (arc tangents, not atan2, as printed);
    psi_p = acos((A cos theta_D - |F_e| cos theta_e)/F);
    beta = phi_D - asin(|F_e| sin theta_e sin(phi_D - phi_e) / (F sin psi_p));
    psi_r = atan(tan beta sin psi_p).
    """
    w = np.asarray(destination_m, dtype=float)
    fe = np.asarray(external_force_n, dtype=float)
    A = np.asarray(force_toward_destination_n, dtype=float)
    F = np.asarray(max_thrust_n, dtype=float)
    w_norm = np.linalg.norm(w, axis=-1)
    fe_norm = np.linalg.norm(fe, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        theta_d = np.arccos(_domain("acos(z_D/|w_D|)", w[..., 2] / w_norm))
        theta_e = np.arccos(_domain("acos(F_ez/|F_e|)", fe[..., 2] / fe_norm))
        phi_d = np.arctan(w[..., 1] / w[..., 0])
        phi_e = np.arctan(fe[..., 1] / fe[..., 0])
        pitch = np.arccos(
            _domain("acos in psi_p", (A * np.cos(theta_d) - fe_norm * np.cos(theta_e)) / F)
        )
        s = fe_norm * np.sin(theta_e) * np.sin(phi_d - phi_e) / (F * np.sin(pitch))
        beta = phi_d - np.arcsin(_domain("asin in beta", s))
        roll = np.arctan(np.tan(beta) * np.sin(pitch))
    if not (np.all(np.isfinite(pitch)) and np.all(np.isfinite(roll))):
        raise InfeasibleError(
            "as-printed Lemma 2 is undefined for this leg (a coordinate of w_D or F_e is 0 "
            "where the printed arc tangents divide by it); use variant 'corrected'"
        )
    return Attitude(pitch, roll)
