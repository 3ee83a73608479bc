"""The three comparisons of validation, each model against the current-only baseline over
the validated part: the battery current at the measurement times, the consumed charge on
the prediction grid, and the remaining flight time where the log knows when it was empty.

The baseline extrapolates the mean measured current of the fit window (or, without one, of
the validated part itself: in-sample); for the remaining time it is the flight stack's
remaining charge / :data:`BASELINE_AVERAGE_S` moving average of the measured current."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uav_energy.calibration.checks import Truth
from uav_energy.calibration.dataset import FlightData
from uav_energy.calibration.series import (
    cumulative_as,
    hold,
    hold_integral,
    measured_consumed,
    measured_current,
    moving_average_a,
)
from uav_energy.calibration.trace import MonitorTrace
from uav_energy.calibration.validation_result import (
    Comparison,
    ErrorFigures,
    ValidationSeries,
    verdict_of,
)
from uav_energy.errors import InputError
from uav_energy.estimator import load_source as rung

BASELINE_AVERAGE_S = 50.0
"""PX4 averages the measured current over about 50 s for its remaining-time estimate."""


@dataclass(frozen=True)
class Compared:
    current: Comparison
    consumed: Comparison
    remaining: Comparison | None
    """None when the log does not say when the pack was empty."""
    series: ValidationSeries
    consumed_source: str
    """Where the measured consumed charge came from (the vehicle's report or an integral)."""


def compare(
    flight: FlightData,
    trace: MonitorTrace,
    *,
    truth: Truth,
    rung_used: str,
    untrusted: bool,
    window: tuple[float, float],
    fit_window: tuple[float, float] | None,
    start_charge_as: float,
    empty_s: float | None,
) -> Compared:
    """The comparisons over ``window`` of the monitor's ``trace`` on ``flight``, judged on the
    ``truth`` current; ``start_charge_as`` is the charge the packs start with (for the
    baseline's remaining time), ``empty_s`` when the log says the pack was empty."""
    ct = trace.load_time_s
    # the quantity the measurement sees: the motors' sum (ESC truth) or the battery current
    ci = trace.motors_a if truth == "esc" else trace.battery_a
    if len(ct) == 0:
        raise InputError(f"{flight.source}: nothing in this log set the monitor's load")
    pt, pr = trace.prediction_time_s, trace.remaining_s
    current_only = rung_used == rung.CURRENT_ONLY

    def verdict(model: ErrorFigures | None, base: ErrorFigures | None, tautology: str) -> str:
        v = verdict_of(model, base, tautology if current_only else "")
        return f"{v}; UNTRUSTWORTHY (see the warning)" if untrusted else v

    # battery current, at the measurement times of the validated part
    mt, mi = measured_current(flight, truth)
    in_fit = (mt >= fit_window[0]) & (mt <= fit_window[1]) if fit_window else None
    in_val = (mt >= window[0]) & (mt <= window[1])
    base_t = mt[in_fit] if in_fit is not None else mt[in_val]
    base_i = mi[in_fit] if in_fit is not None else mi[in_val]
    if len(base_t) == 0:
        raise InputError(f"{flight.source}: no measured current in the fit window")
    span = float(base_t[-1] - base_t[0]) if len(base_t) > 1 else 0.0
    mean_i = float(cumulative_as(base_t, base_i)[-1] / span) if span > 0 else float(np.mean(base_i))
    baseline_name = (
        f"mean measured current of the fit window, {mean_i:.2f} A"
        if fit_window
        else f"mean measured current of the validated part itself, {mean_i:.2f} A (in-sample)"
    )
    model_i_at = hold(mt[in_val], ct, ci)
    current_figures = ErrorFigures.of(model_i_at - mi[in_val])
    current_base = ErrorFigures.of(mean_i - mi[in_val])
    tautology_i = "current only: the model's load is the measured current"
    current = Comparison(
        "battery current",
        "A",
        None if current_only else current_figures,
        current_base,
        baseline_name,
        float(mi[in_val][-1]) if np.any(in_val) else None,
        rung=rung_used,
        verdict=verdict(current_figures, current_base, tautology_i),
        note=f"{tautology_i}: there is no model current to compare" if current_only else "",
    )

    # consumed charge over the validated part, on the prediction grid
    qt, qv, q_source = measured_consumed(flight, truth, mt, mi)
    grid = (pt >= window[0]) & (pt <= min(window[1], qt[-1]))
    g = pt[grid]
    if len(g) < 2:
        raise InputError(f"{flight.source}: the validated part holds no predictions")
    measured_q = np.interp(g, qt, qv) - np.interp(g[0], qt, qv)
    model_q = hold_integral(g, ct, ci) - hold_integral(g[:1], ct, ci)[0]
    base_q = mean_i * (g - g[0])
    consumed_figures = ErrorFigures.of(model_q - measured_q)
    consumed_base = ErrorFigures.of(base_q - measured_q)
    tautology_q = (
        "current only: the model's consumed charge is the measured current integrated (as the "
        "monitor holds each report until the next)"
    )
    consumed = Comparison(
        "consumed charge over the validated part",
        "As",
        consumed_figures,
        consumed_base,
        f"{baseline_name} x elapsed time",
        float(measured_q[-1]),
        rung=rung_used,
        verdict=verdict(consumed_figures, consumed_base, tautology_q),
        note=(
            f"{tautology_q}; its error is how that integral differs from {q_source}"
            if current_only
            else ""
        ),
    )

    # remaining flight time, where the log knows when it was empty
    q0 = start_charge_as
    measured_at = np.interp(g, qt, qv)
    avg = moving_average_a(g, qt, qv, BASELINE_AVERAGE_S)
    with np.errstate(divide="ignore", invalid="ignore"):
        base_rem = np.where(avg > 0, (q0 - measured_at) / avg, np.nan)
    truth_rem = None
    remaining = None
    if empty_s is not None:
        truth_rem = np.where(g <= empty_s, empty_s - g, np.nan)
        ok = np.isfinite(truth_rem)
        model_rem = ErrorFigures.of((pr[grid] - truth_rem)[ok])
        base_rem_fig = ErrorFigures.of((base_rem - truth_rem)[ok])
        remaining = Comparison(
            "remaining flight time",
            "s",
            model_rem,
            base_rem_fig,
            f"remaining charge / {BASELINE_AVERAGE_S:g} s moving average of the measured current",
            float(truth_rem[ok][-1]) if np.any(ok) else None,
            rung=rung_used,
            verdict=verdict_of(model_rem, base_rem_fig)
            + ("; UNTRUSTWORTHY (see the warning)" if untrusted else ""),
            note=(
                "current only: KiBaM at the averaged measured load, against the baseline's "
                "remaining charge / averaged current"
                if current_only
                else ""
            ),
        )
    series = ValidationSeries(
        current_time_s=mt[in_val],
        measured_current_a=mi[in_val],
        model_current_a=model_i_at,
        baseline_current_a=mean_i,
        time_s=g,
        measured_consumed_as=measured_q,
        model_consumed_as=model_q,
        baseline_consumed_as=base_q,
        model_remaining_s=pr[grid],
        baseline_remaining_s=base_rem,
        truth_remaining_s=truth_rem,
    )
    return Compared(current, consumed, remaining, series, q_source)
