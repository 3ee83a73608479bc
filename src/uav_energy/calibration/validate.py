"""How accurate the predictions are on a real flight, next to what a flight stack does.

:func:`validate` replays a log through the :class:`~uav_energy.estimator.monitor.EnergyMonitor`
with a profile and compares, over the validated part of the log:

- the model battery current against the measured one (the ESC sum or the battery's, by
  ``truth``);
- the consumed charge over the validated part: the physics model, driven by the rotor
  speeds of that part, against the measured charge (the integral of the measured current;
  for ``truth="battery"`` the vehicle's own consumed-charge report). The current-only
  baseline extrapolates the mean measured current of the fit window (the first
  ``fit_fraction`` of the log) into the validated part;
- the remaining flight time, when the log knows when the pack was empty (a simulator log's
  truth, or a reported remaining fraction that reaches 1%): ours (KiBaM at the averaged
  model load) against the flight-stack estimate remaining charge / 50 s moving average of
  the measured current, as PX4 computes it.

With ``fit_fraction`` the profile is first calibrated on the first part of the log (by
time) and validated on the rest, in one call, so the figures are out of sample. Without
it the whole log is validated with the given profile, and the baseline's mean current is
the validated part's own (an in-sample oracle: the comparison flatters the baseline).

Every rung of the load ladder (:mod:`uav_energy.estimator.load_source`) is validated, the
rung said in the result and in each comparison (``rotor_source`` restricts it as the
monitor's ``--rotor-source`` does):

- ``esc rpm``: calibrated on the fit window where it can be, else the monitor learns online
  in the fit window and keeps what it learnt;
- ``motor commands``: nothing to calibrate offline (calibration fits ESC rotor speeds); the
  monitor learns online in the fit window from the speeds it makes of the commands, then
  keeps what it learnt. The speeds are checked (:func:`command_warnings`): commands that
  sit at an end of their range, or speeds far from the ESC rpm the log also has, make the
  rung's figures untrustworthy, and the result says so;
- ``current only``: the model's load *is* the measured current, so the current and
  consumed-charge comparisons are not comparisons and say so; the remaining flight time
  (KiBaM at the averaged measured load) still is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from uav_energy.calibration.calibrate import CalibrationResult, calibrate
from uav_energy.calibration.checks import (
    Truth,
    TruthChoice,
    not_the_vehicles_current,
    require_calibratable,
    resolve_truth,
)
from uav_energy.calibration.dataset import FlightData, load_flight
from uav_energy.calibration.plausibility import power_check
from uav_energy.calibration.trace import MonitorTrace, trace_monitor
from uav_energy.errors import InputError
from uav_energy.estimator import load_source as rung
from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor

if TYPE_CHECKING:
    from uav_energy.importers.field_map import FieldMap
from uav_energy.model.kibam import KibamState
from uav_energy.model.load import CurrentMode, check_current_mode
from uav_energy.model.pack import PackBank, PackRole
from uav_energy.model.params import PHANTOM2_E300, VehicleParams

FloatArray = NDArray[np.float64]
BASELINE_AVERAGE_S = 50.0
"""PX4 averages the measured current over about 50 s for its remaining-time estimate."""
EMPTY_FRACTION = 0.01
CLIPPED_SHARE = 0.5
"""The commands rung is untrustworthy when more than half of its commands give four equal
rotor speeds: a flying vehicle's mixer never holds its four motors at one end of the range
for long, so its commands are read on the wrong range."""
SPEED_RATIO_RANGE = (0.5, 2.0)
"""... or when the speeds made of the commands are off the ESC rpm by more than 2x."""


@dataclass(frozen=True)
class ErrorFigures:
    """Model minus measured over the validated part."""

    mean_abs: float
    max_abs: float
    at_end: float
    samples: int

    @classmethod
    def of(cls, error: FloatArray) -> ErrorFigures | None:
        e = np.asarray(error, dtype=float)
        e = e[np.isfinite(e)]
        if len(e) == 0:
            return None
        return cls(float(np.mean(np.abs(e))), float(np.max(np.abs(e))), float(e[-1]), len(e))


@dataclass(frozen=True)
class Comparison:
    quantity: str
    unit: str
    model: ErrorFigures | None
    baseline: ErrorFigures | None
    baseline_name: str
    measured_end: float | None
    """The measured value at the end of the validated part (for a relative figure)."""
    rung: str = rung.ESC_RPM
    """The rung the model's load came from (:mod:`uav_energy.estimator.load_source`)."""
    verdict: str = ""
    """The model against the baseline on the mean |error|, or why it is not a comparison."""
    note: str = ""


def _verdict(
    model: ErrorFigures | None, baseline: ErrorFigures | None, not_a_comparison: str = ""
) -> str:
    if not_a_comparison:
        return f"not a comparison: {not_a_comparison}"
    if model is None or baseline is None:
        return (
            "n/a: the validated part holds no measurement to compare with (the figures "
            "above are n/a for that reason; a smaller --fit-fraction leaves more)"
        )
    if model.mean_abs <= baseline.mean_abs:
        return "model no worse than the baseline (mean |error|)"
    return "model WORSE than the baseline (mean |error|)"


@dataclass(frozen=True)
class ValidationSeries:
    """Time series behind the figures (seconds since the log's start)."""

    current_time_s: FloatArray
    measured_current_a: FloatArray
    model_current_a: FloatArray
    baseline_current_a: float
    time_s: FloatArray
    measured_consumed_as: FloatArray
    model_consumed_as: FloatArray
    baseline_consumed_as: FloatArray
    model_remaining_s: FloatArray
    baseline_remaining_s: FloatArray
    truth_remaining_s: FloatArray | None


@dataclass(frozen=True)
class ValidationResult:
    source: str
    rotor_source: str
    """What the user allowed (auto, commands, current)."""
    rung: str
    """The rung that drove most of the validated part's predictions."""
    rung_shares: dict[str, float]
    """The share of the validated part's predictions on each rung."""
    warnings: tuple[str, ...]
    """One line each: why (part of) the result cannot be trusted."""
    truth: Truth
    truth_reason: str
    current_mode: CurrentMode
    fit_window_s: tuple[float, float] | None
    window_s: tuple[float, float]
    calibration: CalibrationResult | None
    vehicle: VehicleParams
    current: Comparison
    consumed: Comparison
    remaining: Comparison | None
    remaining_note: str
    notes: tuple[str, ...]
    series: ValidationSeries


def _measured_current(flight: FlightData, truth: Truth) -> tuple[FloatArray, FloatArray]:
    if truth == "esc":
        r = flight.rotors
        known = np.any(np.isfinite(r.currents_a), axis=1)
        total = np.nansum(np.where(np.isfinite(r.currents_a), r.currents_a, 0.0), axis=1)
        return r.time_s[known], total[known]
    b = flight.battery
    assert b is not None
    ok = np.isfinite(b.current_a)
    return b.time_s[ok], b.current_a[ok]


def _cumulative(t: FloatArray, i: FloatArray) -> FloatArray:
    if len(t) == 0:
        return np.zeros(0)
    steps = 0.5 * (i[1:] + i[:-1]) * np.diff(t)
    return np.concatenate([[0.0], np.cumsum(steps)])


def _measured_consumed(
    flight: FlightData, truth: Truth, t: FloatArray, i: FloatArray
) -> tuple[FloatArray, FloatArray, str]:
    """Consumed charge as the vehicle reports it (battery truth) or the ESC integral."""
    b = flight.battery
    if truth == "battery" and b is not None:
        ok = np.isfinite(b.consumed_as)
        if np.count_nonzero(ok) >= 2:
            return b.time_s[ok], b.consumed_as[ok] - b.consumed_as[ok][0], "the vehicle's report"
    return t, _cumulative(t, i), "the integral of the measured current"


def _hold(t_query: FloatArray, t: FloatArray, y: FloatArray) -> FloatArray:
    """Zero-order hold of (t, y) at t_query (the value of the last sample at or before)."""
    k = np.searchsorted(t, t_query, side="right") - 1
    out = np.where(k >= 0, y[np.clip(k, 0, len(y) - 1)], np.nan)
    return out.astype(float)


def _start_soc(flight: FlightData) -> tuple[float | None, str]:
    b = flight.battery
    if b is None:
        return None, "packs start full (the log reports no state of charge)"
    soc = b.remaining_fraction[np.isfinite(b.remaining_fraction)]
    if len(soc) == 0 or not 0 < soc[0] <= 1:
        return None, "packs start full (the log reports no state of charge)"
    return float(soc[0]), f"the flying pack starts at {100 * soc[0]:.0f}% (the log's first report)"


def _empty_time_s(flight: FlightData) -> tuple[float | None, str]:
    if flight.truth_empty_time_s is not None:
        return flight.truth_empty_time_s, (
            f"truth: the simulator's pack was empty at {flight.truth_empty_time_s:.1f} s"
        )
    b = flight.battery
    if b is not None:
        ok = np.isfinite(b.remaining_fraction)
        soc = b.remaining_fraction[ok]
        if len(soc):
            low = np.flatnonzero(soc <= EMPTY_FRACTION)
            if len(low):
                t = float(b.time_s[ok][low[0]])
                return t, f"truth: the reported remaining charge reached 1% at {t:.1f} s"
            return None, (
                "no truth for the remaining flight time: the log does not end empty (it ends "
                f"with {100 * soc[-1]:.0f}% remaining as reported); compared instead: the "
                "consumed charge over the validated part"
            )
    return None, (
        "no truth for the remaining flight time: the log does not say when the pack was "
        "empty; compared instead: the consumed charge over the validated part"
    )


def _monitor(
    flight: FlightData,
    vehicle: VehicleParams,
    mode: CurrentMode,
    soc: float | None,
    adapt: bool | None = False,
    rotor_source: str = "auto",
) -> EnergyMonitor:
    from uav_energy.missions import builtin_names, load_mission

    name = flight.mission_name
    mission = load_mission(name) if name and name in builtin_names() else None
    mon = EnergyMonitor(
        MonitorConfig(
            vehicle=vehicle,
            current_mode=mode,
            mission=mission,
            adapt=adapt,
            rotor_source=rotor_source,
        )
    )
    if soc is not None:
        packs = tuple(
            replace(p, state=KibamState.full(p.battery, soc))
            if p.role is PackRole.DISCHARGING
            else p
            for p in mon.bank.packs
        )
        mon.with_bank(PackBank(packs))
    return mon


def planned_rung(flight: FlightData, rotor_source: str = "auto") -> str:
    """The best rung the log has that ``rotor_source`` allows (the monitor decides sample by
    sample; this is what the fit window and the calibration are planned on)."""
    has_current = flight.battery is not None and flight.battery.has_current
    for r, there in (
        (rung.ESC_RPM, flight.rotors.has_speed),
        (rung.COMMANDS, len(flight.command_time_s) > 0),
        (rung.CURRENT_ONLY, has_current),
    ):
        if there and rung.allowed(rotor_source, r):
            return r
    return rung.NONE


def _span_s(flight: FlightData, planned: str) -> tuple[float, float]:
    """The part of the log the planned rung can drive the load in."""
    if planned == rung.ESC_RPM:
        return flight.rotor_span_s
    if planned == rung.COMMANDS:
        return flight.command_span_s
    return flight.battery_current_span_s


def _truth_off_the_rotors(flight: FlightData, planned: str, truth: str | None) -> TruthChoice:
    """Without ESC rpm the monitor's load is a battery current (the motors' through the
    commands, or the measured one): it is judged on the battery current."""
    if truth == "esc":
        raise InputError(
            f"{flight.source}: --truth esc, but the load comes from the {planned} rung: the "
            "monitor's load there is a battery current, not the motors' ESC currents",
            hint="use --truth battery (the default), or --rotor-source auto on a log with ESC rpm",
        )
    if flight.battery is None or not flight.battery.has_current:
        raise InputError(
            f"{flight.source}: the {planned} rung is judged on the battery current, and the "
            "log has none",
            hint="give a log with BATTERY_STATUS/SYS_STATUS (or BAT/CURR) with a current sensor",
        )
    why_not = not_the_vehicles_current(flight)
    reason = (
        f"the {planned} rung: the monitor's load is a battery current, judged on the measured one"
    )
    return TruthChoice("battery", truth is not None, reason + (f" ({why_not})" if why_not else ""))


def validate(
    path: str | Path,
    vehicle: VehicleParams = PHANTOM2_E300,
    *,
    fit_fraction: float | None = None,
    truth: str | None = None,
    current_mode: str = "paper",
    half_window_s: float | None = None,
    pole_pairs: int = 1,
    rotor_source: str = "auto",
    field_map: FieldMap | None = None,
) -> ValidationResult:
    """See the module docstring. ``vehicle`` is the profile to validate, or with
    ``fit_fraction`` the base profile of the calibration on the first part;
    ``rotor_source`` restricts the load's rung as ``MonitorConfig.rotor_source``."""
    mode = check_current_mode(current_mode)
    if fit_fraction is not None and not (0.0 < fit_fraction < 1.0):
        raise InputError(f"--fit-fraction {fit_fraction!r}: must be in (0, 1), e.g. 0.3")
    if rotor_source not in rung.CHOICES:
        raise InputError(
            f"--rotor-source {rotor_source!r}: must be one of {', '.join(rung.CHOICES)}"
        )
    flight = load_flight(path, pole_pairs=pole_pairs, field_map=field_map)
    planned = planned_rung(flight, rotor_source)
    if planned == rung.NONE:
        raise InputError(
            f"{flight.source}: nothing to drive the load with --rotor-source {rotor_source}: "
            f"{rung.WHY[rung.NONE]}",
            hint="--rotor-source auto takes the best the log has",
        )
    if planned == rung.ESC_RPM:
        require_calibratable(flight, "validation")
        choice = resolve_truth([flight], truth)
    else:
        choice = _truth_off_the_rotors(flight, planned, truth)
    chosen = choice.truth
    # the windows are the best rung's whatever rotor_source allows: the rungs of one log
    # are compared on the same fit window and the same baseline
    t_a, t_b = _span_s(flight, planned_rung(flight))
    notes: list[str] = []
    warnings: list[str] = []
    calibration = None
    fit_window = None
    if fit_fraction is not None:
        t_fit = t_a + fit_fraction * (t_b - t_a)
        fit_window = (t_a, t_fit)
        if planned == rung.ESC_RPM:
            calibration = _calibrate_fit_window(
                flight, vehicle, choice, fit_window, half_window_s, notes, warnings
            )
            if calibration is not None:
                vehicle = calibration.vehicle
        elif planned == rung.COMMANDS:
            notes.append(
                "no offline calibration on the motor-commands rung: calibrate fits the motor "
                "model to ESC rotor speeds, and the speeds here are the monitor's own reading "
                "of the commands (through the profile's motor); the monitor learns online "
                "from them in the fit window"
            )
        else:
            notes.append(
                "no calibration on the current-only rung: there is no rotor speed to fit a "
                "motor model to; the measured current is the load"
            )
        window = (t_fit, t_b)
    else:
        window = (t_a, t_b)
    if flight.capacity_param_as:
        vehicle = replace(
            vehicle, battery=replace(vehicle.battery, capacity_as=flight.capacity_param_as)
        )
        notes.append(
            f"capacity {flight.capacity_param_as:.0f} As from the log ({flight.capacity_note})"
        )
    else:
        notes.append(
            f"capacity {vehicle.battery.capacity_as:.0f} As from the profile ({flight.capacity_note})"
        )
    soc, soc_note = _start_soc(flight)
    notes.append(soc_note)
    notes.append(f"model battery current in the {mode!r} mode")

    # the monitor learns the battery current (motors + avionics): judged on the battery
    # current it adapts; judged on the ESC sum (the motors alone) it keeps the calibrated
    # motor, since how a measured battery current splits between them is not observable
    adapt = None if chosen == "battery" else False
    notes.append(
        "the monitor adapts to the measured battery current"
        if adapt is None
        else "the monitor keeps the calibrated profile (judged on the ESC currents: "
        "adaptation learns the battery's)"
    )
    mon = _monitor(flight, vehicle, mode, soc, adapt, rotor_source)
    # held out means held out: the monitor learns in the fit window only
    freeze_at = fit_window[1] if fit_window is not None and adapt is None else None
    if freeze_at is not None:
        notes.append(f"the monitor learns until {freeze_at:.1f} s, then keeps what it learnt")
    trace = trace_monitor(flight, mon, pole_pairs, freeze_at)
    if trace.problem:
        notes.append(f"replay stopped early: {trace.problem}")
    if len(trace.prediction_time_s) == 0:
        raise InputError(f"{flight.source}: the monitor made no prediction from this log")
    shares = trace.rung_shares(*window)
    used = next(iter(shares), planned)
    if len(shares) > 1:
        notes.append(
            "load from: "
            + ", ".join(f"{r} {100 * x:.0f}%" for r, x in shares.items())
            + " of the validated part's predictions"
        )
    if planned == rung.COMMANDS or used == rung.COMMANDS:
        found, said = command_warnings(flight, trace, window)
        warnings += found
        notes += said
    untrusted = used == rung.COMMANDS and any("UNTRUSTWORTHY" in w for w in warnings)
    ct = trace.load_time_s
    # the quantity the measurement sees: the motors' sum (ESC truth) or the battery current
    ci = trace.motors_a if chosen == "esc" else trace.battery_a
    if len(ct) == 0:
        raise InputError(f"{flight.source}: nothing in this log set the monitor's load")
    pt, pr = trace.prediction_time_s, trace.remaining_s
    current_only = used == rung.CURRENT_ONLY

    def verdict(model: ErrorFigures | None, base: ErrorFigures | None, tautology: str) -> str:
        v = _verdict(model, base, tautology if current_only else "")
        return f"{v}; UNTRUSTWORTHY (see the warning)" if untrusted else v

    # battery current, at the measurement times of the validated part
    mt, mi = _measured_current(flight, chosen)
    in_fit = (mt >= fit_window[0]) & (mt <= fit_window[1]) if fit_window else None
    in_val = (mt >= window[0]) & (mt <= window[1])
    base_t = mt[in_fit] if in_fit is not None else mt[in_val]
    base_i = mi[in_fit] if in_fit is not None else mi[in_val]
    if len(base_t) == 0:
        raise InputError(f"{flight.source}: no measured current in the fit window")
    span = float(base_t[-1] - base_t[0]) if len(base_t) > 1 else 0.0
    mean_i = float(_cumulative(base_t, base_i)[-1] / span) if span > 0 else float(np.mean(base_i))
    baseline_name = (
        f"mean measured current of the fit window, {mean_i:.2f} A"
        if fit_window
        else f"mean measured current of the validated part itself, {mean_i:.2f} A (in-sample)"
    )
    model_i_at = _hold(mt[in_val], ct, ci)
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
        rung=used,
        verdict=verdict(current_figures, current_base, tautology_i),
        note=f"{tautology_i}: there is no model current to compare" if current_only else "",
    )

    # consumed charge over the validated part, on the prediction grid
    qt, qv, q_source = _measured_consumed(flight, chosen, mt, mi)
    grid = (pt >= window[0]) & (pt <= min(window[1], qt[-1]))
    g = pt[grid]
    if len(g) < 2:
        raise InputError(f"{flight.source}: the validated part holds no predictions")
    measured_q = np.interp(g, qt, qv) - np.interp(g[0], qt, qv)
    model_q = _hold_integral(g, ct, ci) - _hold_integral(g[:1], ct, ci)[0]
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
        rung=used,
        verdict=verdict(consumed_figures, consumed_base, tautology_q),
        note=(
            f"{tautology_q}; its error is how that integral differs from {q_source}"
            if current_only
            else ""
        ),
    )
    notes.append(f"measured consumed charge: {q_source}")

    # remaining flight time, where the log knows when it was empty
    empty_s, remaining_note = _empty_time_s(flight)
    cap = sum(p.battery.capacity_as for p in mon.bank.packs)
    q0 = cap if soc is None else cap - vehicle.battery.capacity_as * (1.0 - soc)
    measured_at = np.interp(g, qt, qv)
    avg = _moving_average_a(g, qt, qv, BASELINE_AVERAGE_S)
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
            rung=used,
            verdict=_verdict(model_rem, base_rem_fig)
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
    return ValidationResult(
        source=str(path),
        rotor_source=rotor_source,
        rung=used,
        rung_shares=shares,
        warnings=tuple(warnings),
        truth=chosen,
        truth_reason=choice.reason,
        current_mode=mode,
        fit_window_s=fit_window,
        window_s=window,
        calibration=calibration,
        vehicle=vehicle,
        current=current,
        consumed=consumed,
        remaining=remaining,
        remaining_note=remaining_note,
        notes=tuple(notes),
        series=series,
    )


def _calibrate_fit_window(
    flight: FlightData,
    vehicle: VehicleParams,
    choice: TruthChoice,
    fit_window: tuple[float, float],
    half_window_s: float | None,
    notes: list[str],
    warnings: list[str],
) -> CalibrationResult | None:
    """Calibrate on the fit window (ESC rpm). Judged on the battery current, a window that
    cannot be calibrated is learnt online instead; its current is still checked against the
    rotor speeds (a mis-scaled sensor would be learnt as it reads)."""
    part = flight.between(*fit_window)
    try:
        return calibrate(
            [part], vehicle, truth=choice, half_window_s=half_window_s, window_s=fit_window
        )
    except InputError as err:
        if choice.truth != "battery":
            raise
        # the monitor learns online from the fit window anyway: validate that
        notes.append(f"not calibrated ({err}); the monitor learns from the fit window")
    check = power_check([part], vehicle, choice.truth, "base")
    if check.sentence().startswith("WARNING"):
        warnings.append(f"fit window: {check.sentence()}")
    return None


def command_warnings(
    flight: FlightData, trace: MonitorTrace, window: tuple[float, float]
) -> tuple[list[str], list[str]]:
    """(warnings, notes) on the rotor speeds the monitor made of the motor commands in the
    validated ``window``: none at all, commands clipped at an end of their range (four equal
    speeds, :data:`CLIPPED_SHARE`), speeds off the log's ESC rpm (:data:`SPEED_RATIO_RANGE`)."""
    how = trace.commands_note
    t = trace.command_time_s
    inside = (t >= window[0]) & (t <= window[1])
    speeds = trace.command_speeds_rad_s[inside]
    if len(speeds) == 0:
        return [
            "WARNING: the motor commands gave the monitor no rotor speeds in the validated "
            f"part ({how}): the load came from the next rung down"
        ], []
    warnings: list[str] = []
    notes = [f"motor commands: {how}"]
    equal = np.ptp(speeds, axis=1) == 0.0
    share = float(np.mean(equal))
    at_rest = float(np.mean(equal & (speeds[:, 0] == 0.0)))
    if share > CLIPPED_SHARE:
        warnings.append(
            f"WARNING: UNTRUSTWORTHY commands rung: {100 * share:.0f}% of the validated "
            f"part's motor commands give four equal rotor speeds ({100 * at_rest:.0f}% all at "
            "rest): the commands sit at an end of the range they are read on, which is then "
            f"not this vehicle's ({how})"
        )
    else:
        notes.append(
            f"motor commands: {100 * share:.0f}% give four equal rotor speeds (clipped at an "
            "end of the range, or at rest)"
        )
    r = flight.rotors
    if r.has_speed and len(r) >= 2:
        esc = np.column_stack(
            [np.interp(t[inside], r.time_s, _filled(r.speeds_rad_s[:, k])) for k in range(4)]
        )
        both = (speeds > 0) & (esc > 0)
        if np.any(both):
            ratio = float(np.median(speeds[both] / esc[both]))
            lo, hi = SPEED_RATIO_RANGE
            line = (
                f"the rotor speeds made of the commands are {ratio:.2f}x the ESC rpm the log "
                "also has (median)"
            )
            if not lo <= ratio <= hi:
                warnings.append(
                    f"WARNING: UNTRUSTWORTHY commands rung: {line}: the profile's motor (its "
                    "kV) is not this vehicle's, or the command range is wrong; the online fit "
                    "learns a current model on speeds that are not the rotors'"
                )
            else:
                notes.append(f"motor commands: {line}")
    return warnings, notes


def _filled(v: FloatArray) -> FloatArray:
    """NaN (not reported) as 0 for interpolation: an ESC that says nothing is not trusted."""
    return np.where(np.isfinite(v), v, 0.0)


def _hold_integral(t_query: FloatArray, t: FloatArray, y: FloatArray) -> FloatArray:
    """Integral from t[0] of the zero-order hold of (t, y), as the monitor integrates its
    load: each value holds until the next sample."""
    cum = np.concatenate([[0.0], np.cumsum(y[:-1] * np.diff(t))])
    k = np.clip(np.searchsorted(t, t_query, side="right") - 1, 0, len(t) - 1)
    return cum[k] + y[k] * np.clip(t_query - t[k], 0.0, None)


def _moving_average_a(t: FloatArray, qt: FloatArray, qv: FloatArray, window_s: float) -> FloatArray:
    """Trailing average current over ``window_s`` (shorter at the start), from the charge."""
    t_start = np.maximum(t - window_s, qt[0])
    span = t - t_start
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(
            span > 0, (np.interp(t, qt, qv) - np.interp(t_start, qt, qv)) / span, np.nan
        )


def result_dict(v: ValidationResult) -> dict[str, Any]:
    from dataclasses import asdict

    from uav_energy.calibration.report import report_dict

    def comp(c: Comparison | None) -> dict[str, Any] | None:
        if c is None:
            return None
        return {
            "quantity": c.quantity,
            "unit": c.unit,
            "model": None if c.model is None else asdict(c.model),
            "baseline": None if c.baseline is None else asdict(c.baseline),
            "baseline_name": c.baseline_name,
            "measured_end": c.measured_end,
            "rung": c.rung,
            "verdict": c.verdict,
            "note": c.note,
        }

    return {
        "source": v.source,
        "rotor_source": v.rotor_source,
        "rung": v.rung,
        "rung_reason": rung.WHY.get(v.rung, ""),
        "rung_shares": v.rung_shares,
        "warnings": list(v.warnings),
        "truth": v.truth,
        "truth_reason": v.truth_reason,
        "current_mode": v.current_mode,
        "fit_window_s": None if v.fit_window_s is None else list(v.fit_window_s),
        "window_s": list(v.window_s),
        "current": comp(v.current),
        "consumed": comp(v.consumed),
        "remaining": comp(v.remaining),
        "remaining_note": v.remaining_note,
        "notes": list(v.notes),
        "calibration": None if v.calibration is None else report_dict(v.calibration),
        "profile_name": v.vehicle.name,
    }


def result_lines(v: ValidationResult) -> list[str]:
    name = Path(v.source).name
    a, b = v.window_s
    if v.fit_window_s is not None:
        f0, f1 = v.fit_window_s
        head = (
            f"validation of {name}: "
            f"{'calibrated' if v.calibration is not None else 'learnt online'} on "
            f"{f0:.1f}-{f1:.1f} s, validated on the held-out "
            f"{a:.1f}-{b:.1f} s ({b - a:.1f} s)"
        )
    else:
        head = f"validation of {name} with profile {v.vehicle.name!r}: {a:.1f}-{b:.1f} s"
    truth = "the ESC current sum" if v.truth == "esc" else "the battery current"
    out = [head + f"; measured = {truth} (--truth {v.truth}; {v.truth_reason})"]
    out.append(f"load from: {v.rung} ({rung.WHY.get(v.rung, '')}; --rotor-source {v.rotor_source})")
    out += list(v.warnings)
    out += [f"  {n}" for n in v.notes]
    out.append(f"{'':<42}{'physics model':>16}{'current-only baseline':>24}")
    for c in (v.current, v.consumed, v.remaining):
        if c is None:
            continue
        out.append(f"{c.quantity} ({c.unit}) [{c.rung}]; baseline: {c.baseline_name}")
        for label, attr in (
            ("mean |error|", "mean_abs"),
            ("max |error|", "max_abs"),
            ("error at the end", "at_end"),
        ):
            m = getattr(c.model, attr) if c.model else math.nan
            bl = getattr(c.baseline, attr) if c.baseline else math.nan
            extra = ""
            if attr == "at_end" and c.measured_end and c is v.consumed:
                extra = f"   (measured {c.measured_end:.4g} {c.unit}: {100 * m / c.measured_end:+.1f}% vs {100 * bl / c.measured_end:+.1f}%)"
            out.append(f"  {label:<40}{_figure(m):>16}{_figure(bl):>24}{extra}")
        if c.note:
            out.append(f"  ({c.note})")
        out.append(f"  verdict: {c.verdict}")
    if v.remaining is None:
        out.append(v.remaining_note)
    else:
        out.append(f"  ({v.remaining_note})")
    return out


def _figure(x: float) -> str:
    return "n/a" if math.isnan(x) else f"{x:.4g}"
