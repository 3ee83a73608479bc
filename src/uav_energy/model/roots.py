"""Brent's root finder on plain floats: the arithmetic of ``scipy.optimize.brentq``.

The same steps as scipy's C ``brentq`` (Brent 1973, ch. 4: inverse quadratic extrapolation
or secant, bisection when a step would not shrink the bracket fast enough), operation for
operation in IEEE doubles, so it returns the very root scipy returns (a test holds the two
equal, bit for bit, over random KiBaM discharges). It is here so that a replay, whose
flight-time roots fall back on it now and then, does not import scipy.optimize (about
0.3-1 s of a process's start for one function).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from uav_energy.errors import InfeasibleError


def brentq_floats(
    f: Callable[[float], float], a: float, b: float, xtol: float, rtol: float, maxiter: int
) -> float:
    """A root of ``f`` in [a, b] (f(a) and f(b) of opposite signs, or one of them 0), to
    within ``xtol + rtol |x|``, as ``scipy.optimize.brentq(f, a, b, xtol, rtol, maxiter)``
    gives it. Raises :class:`InfeasibleError` when the signs do not bracket a root, a value
    of ``f`` is NaN, or ``maxiter`` steps do not converge (scipy raises ValueError and
    RuntimeError there)."""
    x_prev, x_cur = a, b
    f_prev, f_cur = _finite(f, x_prev), _finite(f, x_cur)
    if f_prev * f_cur > 0.0:
        raise InfeasibleError(f"brentq: f({a!r}) and f({b!r}) have the same sign")
    if f_prev == 0.0:
        return x_prev
    if f_cur == 0.0:
        return x_cur
    x_blk = f_blk = s_prev = s_cur = 0.0
    for _ in range(maxiter):
        if f_prev != 0.0 and f_cur != 0.0 and (f_prev < 0.0) != (f_cur < 0.0):
            # the root lies between x_prev and x_cur: x_prev becomes the contrapoint
            x_blk, f_blk = x_prev, f_prev
            s_prev = s_cur = x_cur - x_prev
        if abs(f_blk) < abs(f_cur):  # keep the best estimate in x_cur
            x_prev, x_cur, x_blk = x_cur, x_blk, x_cur
            f_prev, f_cur, f_blk = f_cur, f_blk, f_cur
        delta = (xtol + rtol * abs(x_cur)) / 2  # the tolerance is 2 delta
        s_bis = (x_blk - x_cur) / 2
        if f_cur == 0.0 or abs(s_bis) < delta:
            return x_cur
        if abs(s_prev) > delta and abs(f_cur) < abs(f_prev):
            if x_prev == x_blk:  # secant
                s_try = -f_cur * (x_cur - x_prev) / (f_cur - f_prev)
            else:  # inverse quadratic extrapolation
                d_prev = (f_prev - f_cur) / (x_prev - x_cur)
                d_blk = (f_blk - f_cur) / (x_blk - x_cur)
                s_try = (
                    -f_cur * (f_blk * d_blk - f_prev * d_prev) / (d_blk * d_prev * (f_blk - f_prev))
                )
            if 2 * abs(s_try) < min(abs(s_prev), 3 * abs(s_bis) - delta):
                s_prev, s_cur = s_cur, s_try  # a good short step
            else:
                s_prev = s_cur = s_bis
        else:
            s_prev = s_cur = s_bis
        x_prev, f_prev = x_cur, f_cur
        if abs(s_cur) > delta:
            x_cur += s_cur
        else:
            x_cur += delta if s_bis > 0 else -delta
        f_cur = _finite(f, x_cur)
    raise InfeasibleError(f"brentq: no convergence in {maxiter} steps on [{a!r}, {b!r}]")


def _finite(f: Callable[[float], float], x: float) -> float:
    fx = f(x)
    if math.isnan(fx):
        raise InfeasibleError(f"brentq: the function is NaN at x = {x!r}")
    return fx


__all__ = ["brentq_floats"]
