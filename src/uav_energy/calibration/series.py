"""The measured series validation compares with: the measured current and consumed charge
of a flight, and the zero-order holds and integrals the monitor's own load follows."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from uav_energy.calibration.checks import Truth
from uav_energy.calibration.dataset import FlightData

FloatArray = NDArray[np.float64]


def measured_current(flight: FlightData, truth: Truth) -> tuple[FloatArray, FloatArray]:
    if truth == "esc":
        r = flight.rotors
        known = np.any(np.isfinite(r.currents_a), axis=1)
        total = np.nansum(np.where(np.isfinite(r.currents_a), r.currents_a, 0.0), axis=1)
        return r.time_s[known], total[known]
    b = flight.battery
    assert b is not None
    ok = np.isfinite(b.current_a)
    return b.time_s[ok], b.current_a[ok]


def cumulative_as(t: FloatArray, i: FloatArray) -> FloatArray:
    if len(t) == 0:
        return np.zeros(0)
    steps = 0.5 * (i[1:] + i[:-1]) * np.diff(t)
    return np.concatenate([[0.0], np.cumsum(steps)])


def measured_consumed(
    flight: FlightData, truth: Truth, t: FloatArray, i: FloatArray
) -> tuple[FloatArray, FloatArray, str]:
    """Consumed charge as the vehicle reports it (battery truth) or the ESC integral."""
    b = flight.battery
    if truth == "battery" and b is not None:
        ok = np.isfinite(b.consumed_as)
        if np.count_nonzero(ok) >= 2:
            return b.time_s[ok], b.consumed_as[ok] - b.consumed_as[ok][0], "the vehicle's report"
    return t, cumulative_as(t, i), "the integral of the measured current"


def hold(t_query: FloatArray, t: FloatArray, y: FloatArray) -> FloatArray:
    """Zero-order hold of (t, y) at t_query (the value of the last sample at or before)."""
    k = np.searchsorted(t, t_query, side="right") - 1
    out = np.where(k >= 0, y[np.clip(k, 0, len(y) - 1)], np.nan)
    return out.astype(float)


def filled(v: FloatArray) -> FloatArray:
    """NaN (not reported) as 0 for interpolation: an ESC that says nothing is not trusted."""
    return np.where(np.isfinite(v), v, 0.0)


def hold_integral(t_query: FloatArray, t: FloatArray, y: FloatArray) -> FloatArray:
    """Integral from t[0] of the zero-order hold of (t, y), as the monitor integrates its
    load: each value holds until the next sample."""
    cum = np.concatenate([[0.0], np.cumsum(y[:-1] * np.diff(t))])
    k = np.clip(np.searchsorted(t, t_query, side="right") - 1, 0, len(t) - 1)
    return cum[k] + y[k] * np.clip(t_query - t[k], 0.0, None)


def moving_average_a(t: FloatArray, qt: FloatArray, qv: FloatArray, window_s: float) -> FloatArray:
    """Trailing average current over ``window_s`` (shorter at the start), from the charge."""
    t_start = np.maximum(t - window_s, qt[0])
    span = t - t_start
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(
            span > 0, (np.interp(t, qt, qv) - np.interp(t_start, qt, qv)) / span, np.nan
        )
