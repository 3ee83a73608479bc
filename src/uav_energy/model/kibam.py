"""Kinetic Battery Model (Jongerden & Haverkort; paper eqs. well1, well2, y1, y2).

Two wells: available charge y1 (height h1 = y1/omega) and bound charge y2
(height h2 = y2/(1-omega)), with a signed current I (positive = charging):

    dy1/dt =  I + k_F (h2 - h1)                 (eq. well1)
    dy2/dt =     -k_F (h2 - h1)                 (eq. well2)

For constant I over delta = t_f - t_0, with k' = k_F / (omega (1 - omega)) and y = y1 + y2:

    y1(t_f) = y1 e^{-k' delta} + (y k' omega + I)(1 - e^{-k' delta})/k'
              + I omega (k' delta - 1 + e^{-k' delta})/k'          (eq. y1)
    y2(t_f) = y2 e^{-k' delta} + y (1 - omega)(1 - e^{-k' delta})
              + I (1 - omega)(k' delta - 1 + e^{-k' delta})/k'      (eq. y2)

The pack is *empty* when y1 reaches 0, even with bound charge left. The ratios
(1-e^{-x})/k' and (x-1+e^{-x})/k' are evaluated without cancellation for small
x = k' delta (k' is ~5e-6 /s with Table I, so x is tiny over a flight), and exactly
for k_F = 0 (no flow between the wells).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_energy.errors import InfeasibleError
from uav_energy.model.params import BatteryParams
from uav_energy.model.roots import brentq_floats

FloatArray = NDArray[np.float64]


MAX_HORIZON_S = 1e12
"""Times to empty beyond this (some 30,000 years: a vanishing discharge) are reported as inf."""


@dataclass(frozen=True)
class KibamState:
    """Charge in the two wells, in ampere-seconds."""

    available_charge_as: float
    bound_charge_as: float

    @property
    def total_charge_as(self) -> float:
        return self.available_charge_as + self.bound_charge_as

    @classmethod
    def full(cls, battery: BatteryParams, state_of_charge: float = 1.0) -> KibamState:
        """Wells at equilibrium holding ``state_of_charge`` of B: y1 = omega q B, y2 = (1-omega) q B."""
        if not (0.0 <= state_of_charge <= 1.0):
            raise InfeasibleError(f"state of charge must be in [0, 1], got {state_of_charge!r}")
        q = state_of_charge * battery.capacity_as
        w = battery.splitting_factor
        return cls(w * q, (1.0 - w) * q)

    def state_of_charge(self, battery: BatteryParams) -> float:
        return self.total_charge_as / battery.capacity_as


def flow_rate_per_s(battery: BatteryParams) -> float:
    """k' = k_F / (omega (1 - omega))."""
    w = battery.splitting_factor
    return battery.rate_constant_per_s / (w * (1.0 - w))


def _phi1(k: float, delta: FloatArray) -> FloatArray:
    """(1 - e^{-k delta}) / k, -> delta as k -> 0."""
    x = k * delta
    return np.where(x > 1e-8, -np.expm1(-x) / (k if k > 0 else 1.0), delta * (1.0 - x / 2.0))


def _phi2(k: float, delta: FloatArray) -> FloatArray:
    """(k delta - 1 + e^{-k delta}) / k, -> 0 as k -> 0 (series below x = 1e-4)."""
    x = k * delta
    series = delta * x * (0.5 - x / 6.0 + x * x / 24.0)
    exact = (x + np.expm1(-x)) / (k if k > 0 else 1.0)
    return np.where(x > 1e-4, exact, series)


def wells(
    battery: BatteryParams,
    available_charge_as: ArrayLike,
    bound_charge_as: ArrayLike,
    current_a: ArrayLike,
    duration_s: ArrayLike,
) -> tuple[FloatArray, FloatArray]:
    """(y1, y2) after ``duration_s`` at constant signed ``current_a`` (eqs. y1, y2).

    Every argument broadcasts (many packs, currents or durations at once). No clipping:
    a negative y1 means the pack went empty inside the interval (see :func:`time_to_empty_s`).
    """
    w = battery.splitting_factor
    k = flow_rate_per_s(battery)
    args = (available_charge_as, bound_charge_as, current_a, duration_s)
    if all(isinstance(x, float | int) for x in args):
        a, b, c, d = (float(x) for x in args)  # type: ignore[arg-type]
        s1, s2 = wells_scalar(w, k, a, b, c, d)
        return s1, s2  # type: ignore[return-value]
    y1 = np.asarray(available_charge_as, dtype=float)
    y2 = np.asarray(bound_charge_as, dtype=float)
    current = np.asarray(current_a, dtype=float)
    delta = np.asarray(duration_s, dtype=float)
    y = y1 + y2
    decay = np.exp(-k * delta)
    p1, p2 = _phi1(k, delta), _phi2(k, delta)
    # (y k' w + I) phi1 written as y w (1 - e) + I phi1 keeps k -> 0 exact.
    new_y1 = y1 * decay + y * w * (1.0 - decay) + current * p1 + current * w * p2
    new_y2 = y2 * decay + y * (1.0 - w) * (1.0 - decay) + current * (1.0 - w) * p2
    return new_y1, new_y2


def wells_scalar(
    w: float, k: float, y1: float, y2: float, current: float, delta: float
) -> tuple[float, float]:
    """The same closed form as :func:`wells` in plain floats (the online hot path)."""
    decay, p1, p2 = wells_coefficients(k, delta)
    return wells_apply(w, y1, y2, current, decay, p1, p2)


def wells_coefficients(k: float, delta: float) -> tuple[float, float, float]:
    """e^{-k' delta}, phi1 = (1 - e^{-k' delta})/k' and phi2 = (k' delta - 1 + e^{-k' delta})/k'
    (series where they would cancel): the part of the closed form that depends on the
    step alone, the same for every step of a fixed sample interval."""
    x = k * delta
    decay = math.exp(-x)
    p1 = -math.expm1(-x) / k if x > 1e-8 else delta * (1.0 - x / 2.0)
    p2 = (x + math.expm1(-x)) / k if x > 1e-4 else delta * x * (0.5 - x / 6.0 + x * x / 24.0)
    return decay, p1, p2


def wells_apply(
    w: float, y1: float, y2: float, current: float, decay: float, p1: float, p2: float
) -> tuple[float, float]:
    """The closed form (eqs. y1, y2) from :func:`wells_coefficients` of the step."""
    y = y1 + y2
    new_y1 = y1 * decay + y * w * (1.0 - decay) + current * p1 + current * w * p2
    new_y2 = y2 * decay + y * (1.0 - w) * (1.0 - decay) + current * (1.0 - w) * p2
    return new_y1, new_y2


def check_step(current_a: float, duration_s: float) -> None:
    """Raise InfeasibleError unless a step of ``duration_s`` at ``current_a`` can be taken."""
    if duration_s < 0 or not math.isfinite(duration_s) or not math.isfinite(current_a):
        raise InfeasibleError(
            f"KiBaM step needs a finite duration >= 0 and a finite current, "
            f"got {duration_s!r} s at {current_a!r} A"
        )


def advance(
    battery: BatteryParams, state: KibamState, current_a: float, duration_s: float
) -> KibamState:
    """The state after ``duration_s`` at constant signed ``current_a`` (closed form)."""
    check_step(current_a, duration_s)
    y1, y2 = wells_scalar(
        battery.splitting_factor,
        flow_rate_per_s(battery),
        float(state.available_charge_as),
        float(state.bound_charge_as),
        float(current_a),
        float(duration_s),
    )
    return KibamState(y1, y2)


def wells_ode(
    battery: BatteryParams,
    state: KibamState,
    current_a: float,
    duration_s: float,
    *,
    rtol: float = 1e-11,
    atol: float = 1e-9,
) -> KibamState:
    """Integrate eqs. well1-well2 numerically (scipy, DOP853): a cross-check of the closed form."""
    from scipy.integrate import solve_ivp  # here: scipy.integrate takes ~0.5 s to import

    w = battery.splitting_factor
    kf = battery.rate_constant_per_s

    def rhs(_t: float, y: FloatArray) -> list[float]:
        flow = kf * (y[1] / (1.0 - w) - y[0] / w)
        return [current_a + flow, -flow]

    sol = solve_ivp(
        rhs,
        (0.0, duration_s),
        [state.available_charge_as, state.bound_charge_as],
        method="DOP853",
        rtol=rtol,
        atol=atol,
    )
    return KibamState(float(sol.y[0, -1]), float(sol.y[1, -1]))


@dataclass(frozen=True)
class CurrentSegment:
    """A constant signed current (A, positive = charging) held for ``duration_s``."""

    current_a: float
    duration_s: float


def run_profile(
    battery: BatteryParams, state: KibamState, profile: Sequence[CurrentSegment]
) -> list[KibamState]:
    """The states at the end of each segment of a piecewise-constant current profile."""
    out = []
    for seg in profile:
        state = advance(battery, state, seg.current_a, seg.duration_s)
        out.append(state)
    return out


PROFILE_MAX_FLOW_EXPONENT = 20.0
"""k' times a profile's length up to which :func:`profile_states` is vectorised (beyond it
the rescaled sums would lose digits; the caller steps the segments one by one)."""


def profile_states(
    battery: BatteryParams,
    state: KibamState,
    currents_a: ArrayLike,
    durations_s: ArrayLike,
) -> tuple[FloatArray, FloatArray] | None:
    """(y1, y2) at the end of every segment of a piecewise-constant current profile, all at
    once: the states :func:`run_profile` steps to one by one, without a Python step each.

    The same closed form (eqs. y1, y2), written in the total y = y1 + y2 and the offset
    z = y1 - omega y from the wells' equilibrium: y moves by I delta, and z relaxes at k'
    towards I (1 - omega) / k', z(delta) = z e^{-k' delta} + I (1 - omega)(1 - e^{-k' delta})/k'.
    Over segments ending at times D_n that recurrence sums to
    z_n = e^{-k' D_n} (z_0 + sum_{j <= n} I_j (1 - omega) e^{k' D_{j-1}} (e^{k' d_j} - 1)/k').
    None when k' D is too large for that sum in floating point (see
    ``PROFILE_MAX_FLOW_EXPONENT``) or an input is not finite.
    """
    i = np.asarray(currents_a, dtype=float)
    d = np.asarray(durations_s, dtype=float)
    w = battery.splitting_factor
    k = flow_rate_per_s(battery)
    ends = np.cumsum(d)
    if len(d) == 0 or not (np.all(np.isfinite(i)) and np.all(np.isfinite(d))):
        return None
    if k * ends[-1] > PROFILE_MAX_FLOW_EXPONENT or np.any(d < 0):
        return None
    y0, z0 = state.total_charge_as, state.available_charge_as - w * state.total_charge_as
    totals = y0 + np.cumsum(i * d)
    starts = ends - d
    growth = np.exp(k * starts) * _phi1(k, d) * np.exp(k * d)  # e^{k'D_{j-1}} (e^{k'd_j} - 1)/k'
    z = np.exp(-k * ends) * (z0 + np.cumsum(i * (1.0 - w) * growth))
    y1 = w * totals + z
    return y1, totals - y1


def time_to_empty_s(
    battery: BatteryParams,
    state: KibamState,
    current_a: float,
    *,
    reserve_as: float = 0.0,
) -> float:
    """Time until the available well y1 falls to ``reserve_as`` at a constant signed current.

    Root finding (Brent) on the closed form (eq. y1). With the derivative
    dy1/dt = e^{-k't} (k'(omega y - y1) + I (1 - omega)) + I omega, y1 has at most one
    turning point, so the first crossing is the only one:

    - discharge (I < 0): y1 reaches the reserve before the total y = y0 + I t does (y2 stays
      positive while y1 >= 0), so the root lies in [0, (y0 - reserve)/|I|];
    - I >= 0: y1 can only fall (towards its turning point, or towards omega y when I = 0)
      while it is above equilibrium; the crossing, if any, lies before that point.

    Returns ``inf`` when y1 never gets there (or only after more than ``MAX_HORIZON_S``),
    0.0 when it is already at or below the reserve.
    """
    if not (math.isfinite(current_a) and math.isfinite(reserve_as)):
        raise InfeasibleError(
            f"time to empty needs a finite current and reserve, got {current_a!r} A"
        )
    return time_to_empty_floats(
        battery.splitting_factor,
        flow_rate_per_s(battery),
        float(state.available_charge_as),
        float(state.bound_charge_as),
        float(current_a),
        float(reserve_as),
    )


def time_to_empty_floats(
    w: float, k: float, y1: float, y2: float, current_a: float, target: float
) -> float:
    """:func:`time_to_empty_s` on plain floats (omega, k', the wells, the finite signed
    current and reserve), for callers that already hold them (flight-time predictions)."""
    if y1 <= target:
        return 0.0
    y = y1 + y2

    def excess(t: float) -> float:
        return wells_scalar(w, k, y1, y2, current_a, t)[0] - target

    if current_a < 0.0:
        hi = (y - target) / -current_a
        if not hi <= MAX_HORIZON_S:
            return math.inf  # a discharge so small (down to denormals) it never matters
        t = _newton_discharge(w, k, y1, y, current_a, target, hi)
        return t if t is not None else _brent(excess, hi)
    slope = k * (w * y - y1) + current_a * (1.0 - w)  # coefficient of e^{-k't} in dy1/dt
    if k == 0.0 or slope >= 0.0:
        return math.inf  # y1 never decreases
    if current_a == 0.0:
        floor = w * y  # y1 relaxes monotonically towards omega y
        if floor >= target:
            return math.inf
        return math.log((y1 - floor) / (target - floor)) / k
    decay_at_turn = current_a * w / -slope
    if decay_at_turn >= 1.0:
        return math.inf
    t_turn = -math.log(decay_at_turn) / k
    if excess(t_turn) > 0.0:
        return math.inf
    return _brent(excess, t_turn)


def _newton_discharge(
    w: float, k: float, y1: float, y: float, current_a: float, target: float, hi: float
) -> float | None:
    """Newton's method on the closed form with the analytic derivative (from omega, k', y1
    and the total y). y1 is either convex or concave for all t (y1'' = -k' e^{-k't} A, and
    A = k'(omega y - y1) + I (1 - omega) keeps its sign), so past its turning point the
    iterates approach the root from one side after at most one step. The start is the root of y1's second-order Taylor
    expansion at t = 0 (slope I + k'(omega y - y1), curvature -k' A), which is within
    (k't)^2 of the root where the no-flow guess (y1 - target)/|I| is within k't: one or
    two Newton steps fewer. None if it does not settle (Brent then)."""
    excess = y1 - target
    t = excess / -current_a  # no flow
    s0 = current_a + k * (w * y - y1)
    if s0 < 0.0:
        curvature = -k * (k * (w * y - y1) + current_a * (1.0 - w))
        disc = s0 * s0 - 2.0 * curvature * excess
        # the smaller positive root of excess + s0 t + curvature t^2 / 2, written without
        # cancellation as 2 excess / (-s0 + sqrt(disc)); the linear guess if there is none
        t = 2.0 * excess / (-s0 + math.sqrt(disc)) if disc >= 0.0 else excess / -s0
    t = min(max(t, 0.0), hi)
    # y1(t) in the form of profile_states: omega (y + I t) + z e^{-k't} + I (1 - omega) phi1(t),
    # with z = y1 - omega y; its derivative reuses the same exponential
    z = y1 - w * y
    drive = current_a * (1.0 - w)
    pull = drive - k * z  # dz/dt at t = 0
    for _ in range(30):
        x = k * t
        e = math.exp(-x)
        p1 = -math.expm1(-x) / k if x > 1e-8 else t * (1.0 - x / 2.0)
        f1 = w * (y + current_a * t) + z * e + drive * p1
        slope = e * pull + current_a * w
        if slope >= 0.0:
            return None
        step = (f1 - target) / slope
        t_new = t - step
        if not (0.0 <= t_new <= hi * (1.0 + 1e-12)):
            return None
        tol = 1e-9 + 4e-16 * t_new
        if abs(step) <= tol:
            return t_new
        # Newton's error after this step is f''/(2 f') step^2 (f'' = -k' e pull), to within
        # a factor e^(k'|step|): once twice that is within the tolerance, t_new is the root
        # and the step that would only confirm it is not taken
        if k * abs(step) < 0.1 and k * e * abs(pull) * step * step <= tol * -slope:
            return t_new
        t = t_new
    return None


def _brent(f: Callable[[float], float], hi: float) -> float:
    if f(hi) > 0.0:  # only by rounding at the exact bound
        return hi
    # scipy's brentq step for step (the same root), without importing scipy.optimize
    return brentq_floats(f, 0.0, hi, xtol=1e-9, rtol=4 * np.finfo(float).eps, maxiter=200)


def time_to_empty_profile_s(
    battery: BatteryParams,
    state: KibamState,
    profile: Sequence[CurrentSegment],
    *,
    reserve_as: float = 0.0,
) -> float:
    """Time until y1 reaches ``reserve_as`` along a piecewise-constant profile (inf if it doesn't)."""
    elapsed = 0.0
    for seg in profile:
        t = time_to_empty_s(battery, state, seg.current_a, reserve_as=reserve_as)
        if t <= seg.duration_s:
            return elapsed + t
        state = advance(battery, state, seg.current_a, seg.duration_s)
        elapsed += seg.duration_s
    return math.inf


def consumed_fraction(initial: KibamState, final: KibamState) -> float:
    """gamma = 1 - (y1(t_f) + y2(t_f)) / (y1(t_0) + y2(t_0)) (Fig. 5); negative = gained."""
    return 1.0 - final.total_charge_as / initial.total_charge_as
