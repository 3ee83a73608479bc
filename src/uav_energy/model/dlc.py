"""Distributed laser charging (Zhang et al. 2018; paper eqs. DLC, DLC2, EEH).

    alpha = (sigma / kappa) (lambda / chi)^(-rho)        laser attenuation
    nu(d) = exp(-alpha d)                                average transmission efficiency
    P0    = a1 a2 nu P_s + a2 b1 nu + b2                 harvested power (eq. DLC)

With the visibility kappa in km, alpha is per km (about 0.951/km for Table I); keeping the
visibility in metres gives alpha per metre directly (about 9.51e-4 /m). Using the per-km
value with distances in metres is a classic bug (nu(100 m) ~ 1e-41).

The receiver cannot deliver more than the pack accepts, P_ch = I_ch e_nom, nor less than
nothing: P0 is clipped to [0, P_ch]. Hence the source bound (eq. DLC2)
P_s <= (P_ch - a2 b1 nu - b2) / (a1 a2 nu), and P0 > 0 only above the threshold
P_s > -(a2 b1 nu + b2) / (a1 a2 nu).

Erratum 6: the printed E_harv has one nu too many (a1 a2 nu * integral(nu P_s dt)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_energy.model.motor import Variant, check_variant
from uav_energy.model.params import DlcParams

FloatArray = NDArray[np.float64]


def attenuation_per_m(dlc: DlcParams) -> float:
    """alpha = (sigma/kappa)(lambda/chi)^(-rho), per metre (visibility kappa in metres)."""
    return (dlc.sigma / dlc.visibility_m) * (dlc.wavelength_m / dlc.chi_m) ** (
        -dlc.size_distribution
    )


def transmission_efficiency(dlc: DlcParams, distance_m: ArrayLike) -> FloatArray:
    """nu(d) = exp(-alpha d), d in metres (negative distances are rejected as invalid)."""
    one = isinstance(distance_m, float | int)  # one distance (the online path): plain floats
    d = distance_m if one else np.asarray(distance_m, dtype=float)
    valid = 0.0 <= d < math.inf if one else bool(np.all((d >= 0) & np.isfinite(d)))  # type: ignore[operator]
    if not valid:
        from uav_energy.errors import InfeasibleError

        raise InfeasibleError("DLC distance must be a finite number of metres >= 0")
    alpha = attenuation_per_m(dlc)
    return math.exp(-alpha * d) if one else np.exp(-alpha * d)  # type: ignore[arg-type,operator,return-value]


def _plain_or_array(x: ArrayLike) -> float | FloatArray:
    """A plain number stays one (the online per-sample path); anything else becomes an array."""
    return x if isinstance(x, float | int) else np.asarray(x, dtype=float)


def distance_m(position_m: ArrayLike, source_m: ArrayLike) -> FloatArray:
    """d(w, w_s) = ||w - w_s||."""
    if isinstance(position_m, tuple) and isinstance(source_m, tuple):
        return math.dist(position_m, source_m)  # type: ignore[return-value]
    return np.linalg.norm(np.asarray(position_m, float) - np.asarray(source_m, float), axis=-1)


def harvested_power_unclipped_w(
    dlc: DlcParams, source_power_w: ArrayLike, nu: ArrayLike
) -> FloatArray:
    """a1 a2 nu P_s + a2 b1 nu + b2, the curve fit of eq. DLC (may be negative or above P_ch)."""
    ps, n = _plain_or_array(source_power_w), _plain_or_array(nu)
    return dlc.a1 * dlc.a2 * n * ps + dlc.a2 * dlc.b1_w * n + dlc.b2_w  # type: ignore[return-value]


def harvested_power_w(
    dlc: DlcParams, source_power_w: ArrayLike, nu: ArrayLike, max_charge_power_w: float
) -> FloatArray:
    """P0 of eq. DLC, clipped to 0 <= P0 <= P_ch (what the receiver can put into the pack)."""
    if isinstance(source_power_w, float | int) and isinstance(nu, float | int):
        p0 = float(harvested_power_unclipped_w(dlc, source_power_w, nu))
        return min(max(p0, 0.0), max_charge_power_w)  # type: ignore[return-value]
    return np.clip(harvested_power_unclipped_w(dlc, source_power_w, nu), 0.0, max_charge_power_w)


@dataclass(frozen=True)
class Harvest:
    """What the laser gives at one position: the distance to the source, the source power
    (the given one, else the eq. DLC2 bound at that distance) and the harvested P0."""

    distance_m: float
    source_power_w: float
    harvested_power_w: float


def harvest_at(
    dlc: DlcParams,
    position_m: ArrayLike,
    source_m: ArrayLike,
    max_charge_power_w: float,
    source_power_w: float | None = None,
) -> Harvest:
    """P0 at ``position_m`` from a source at ``source_m`` (eqs. DLC, DLC2): the one
    harvest computation of the simulator's truth and the monitor's estimate."""
    d = float(distance_m(position_m, source_m))
    nu = float(transmission_efficiency(dlc, d))
    if not nu > 0.0:  # so far that the beam is absorbed to the last digit: nothing arrives
        ps = 0.0 if source_power_w is None else float(source_power_w)
        return Harvest(d, ps, float(harvested_power_w(dlc, 0.0, 0.0, max_charge_power_w)))
    ps = (
        float(max_source_power_w(dlc, nu, max_charge_power_w))
        if source_power_w is None
        else float(source_power_w)
    )
    return Harvest(d, ps, float(harvested_power_w(dlc, ps, nu, max_charge_power_w)))


def max_source_power_w(dlc: DlcParams, nu: ArrayLike, max_charge_power_w: float) -> FloatArray:
    """Eq. DLC2: the source power at which P0 reaches P_ch; more is wasted."""
    n = _plain_or_array(nu)
    if isinstance(n, float):  # no light arrives (nu underflowed to 0): no power is enough
        bound = (
            math.inf
            if n <= 0.0
            else (max_charge_power_w - dlc.a2 * dlc.b1_w * n - dlc.b2_w) / (dlc.a1 * dlc.a2 * n)
        )
        return bound  # type: ignore[return-value]
    with np.errstate(divide="ignore"):
        return (max_charge_power_w - dlc.a2 * dlc.b1_w * n - dlc.b2_w) / (dlc.a1 * dlc.a2 * n)


def min_source_power_w(dlc: DlcParams, nu: ArrayLike) -> FloatArray:
    """The source power below which nothing is harvested (P0 = 0)."""
    n = np.asarray(nu, dtype=float)
    return -(dlc.a2 * dlc.b1_w * n + dlc.b2_w) / (dlc.a1 * dlc.a2 * n)


def source_power_for_w(dlc: DlcParams, harvested_power: ArrayLike, nu: ArrayLike) -> FloatArray:
    """The P_s that yields a given P0 at efficiency nu (inverse of eq. DLC)."""
    p0 = np.asarray(harvested_power, dtype=float)
    n = np.asarray(nu, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):  # nu = 0: no power is enough (inf)
        return (p0 - dlc.a2 * dlc.b1_w * n - dlc.b2_w) / (dlc.a1 * dlc.a2 * n)


def max_distance_for_power_m(
    dlc: DlcParams, harvested_power: float, source_power_w: float
) -> float:
    """The largest distance at which ``source_power_w`` still yields ``harvested_power``.

    Solves a1 a2 nu P_s + a2 b1 nu + b2 = P0 for nu, then d = -ln(nu)/alpha.
    Returns 0.0 if even nu = 1 is not enough, inf if the fit needs no distance limit.
    """
    slope = dlc.a1 * dlc.a2 * source_power_w + dlc.a2 * dlc.b1_w
    if slope <= 0:
        return 0.0
    nu = (harvested_power - dlc.b2_w) / slope
    if nu > 1.0:
        return 0.0
    if nu <= 0.0:
        return float("inf")
    return float(-np.log(nu) / attenuation_per_m(dlc))


def efficiency(harvested_power: ArrayLike, source_power_w: ArrayLike) -> FloatArray:
    """zeta = P0 / P_s (0 where P_s = 0)."""
    p0 = np.asarray(harvested_power, dtype=float)
    ps = np.asarray(source_power_w, dtype=float)
    return np.where(ps > 0, p0 / np.where(ps > 0, ps, 1.0), 0.0)


def harvested_energy_j(
    dlc: DlcParams,
    source_power_w: ArrayLike,
    nu: ArrayLike,
    duration_s: ArrayLike,
    max_charge_power_w: float,
    variant: Variant = "corrected",
) -> FloatArray:
    """E_harv over ``duration_s`` at constant nu and P_s (eq. EEH).

    Corrected (erratum 6): E = a1 a2 int(nu P_s) + a2 b1 int(nu) + b2 dt, clipped per instant
    to [0, P_ch] like :func:`harvested_power_w`. ``as_printed``: the printed form with the
    extra nu, a1 a2 nu int(nu P_s dt) + ..., unclipped, literally.
    """
    check_variant(variant)
    dt = np.asarray(duration_s, dtype=float)
    if variant == "as_printed":
        n = np.asarray(nu, dtype=float)
        ps = np.asarray(source_power_w, dtype=float)
        return dlc.a1 * dlc.a2 * n * (n * ps * dt) + dlc.a2 * dlc.b1_w * n * dt + dlc.b2_w * dt
    return harvested_power_w(dlc, source_power_w, nu, max_charge_power_w) * dt


def harvested_energy_along_j(
    dlc: DlcParams,
    source_power_w: ArrayLike,
    distances_m: ArrayLike,
    times_s: ArrayLike,
    max_charge_power_w: float,
) -> float:
    """E_harv = integral of P0(t) dt for a sampled distance history (trapezoidal rule)."""
    nu = transmission_efficiency(dlc, distances_m)
    p0 = harvested_power_w(dlc, source_power_w, nu, max_charge_power_w)
    return float(np.trapezoid(p0, np.asarray(times_s, dtype=float)))
