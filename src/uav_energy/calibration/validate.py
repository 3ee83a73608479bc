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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uav_energy.calibration.calibrate import CalibrationResult, calibrate
from uav_energy.calibration.checks import Truth, require_calibratable, resolve_truth
from uav_energy.calibration.dataset import FlightData, load_flight
from uav_energy.errors import InputError
from uav_energy.estimator.config import MonitorConfig
from uav_energy.estimator.monitor import EnergyMonitor
from uav_energy.model.kibam import KibamState
from uav_energy.model.load import CurrentMode, check_current_mode
from uav_energy.model.pack import PackBank, PackRole
from uav_energy.model.params import PHANTOM2_E300, VehicleParams

FloatArray = NDArray[np.float64]
BASELINE_AVERAGE_S = 50.0
"""PX4 averages the measured current over about 50 s for its remaining-time estimate."""
EMPTY_FRACTION = 0.01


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
) -> EnergyMonitor:
    from uav_energy.missions import builtin_names, load_mission

    name = flight.mission_name
    mission = load_mission(name) if name and name in builtin_names() else None
    mon = EnergyMonitor(
        MonitorConfig(vehicle=vehicle, current_mode=mode, mission=mission, adapt=adapt)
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


def validate(
    path: str | Path,
    vehicle: VehicleParams = PHANTOM2_E300,
    *,
    fit_fraction: float | None = None,
    truth: str | None = None,
    current_mode: str = "paper",
    half_window_s: float | None = None,
    pole_pairs: int = 1,
) -> ValidationResult:
    """See the module docstring. ``vehicle`` is the profile to validate, or with
    ``fit_fraction`` the base profile of the calibration on the first part."""
    mode = check_current_mode(current_mode)
    if fit_fraction is not None and not (0.0 < fit_fraction < 1.0):
        raise InputError(f"--fit-fraction {fit_fraction!r}: must be in (0, 1), e.g. 0.3")
    flight = load_flight(path, pole_pairs=pole_pairs)
    require_calibratable(flight, "validation")
    choice = resolve_truth([flight], truth)
    chosen = choice.truth
    t_a, t_b = flight.rotor_span_s
    notes: list[str] = []
    calibration = None
    fit_window = None
    if fit_fraction is not None:
        t_fit = t_a + fit_fraction * (t_b - t_a)
        fit_window = (t_a, t_fit)
        try:
            calibration = calibrate(
                [flight.between(t_a, t_fit)],
                vehicle,
                truth=choice,
                half_window_s=half_window_s,
                window_s=fit_window,
            )
        except InputError as err:
            if chosen != "battery":
                raise
            # the monitor learns online from the fit window anyway: validate that
            notes.append(f"not calibrated ({err}); the monitor learns from the fit window")
        else:
            vehicle = calibration.vehicle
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
    mon = _monitor(flight, vehicle, mode, soc, adapt)
    # held out means held out: the monitor learns in the fit window only
    freeze_at = fit_window[1] if fit_window is not None and adapt is None else None
    if freeze_at is not None:
        notes.append(f"the monitor learns until {freeze_at:.1f} s, then keeps what it learnt")
    (ct, c_motors, c_battery), (pt, pr), problem = _replay(flight, mon, pole_pairs, freeze_at)
    # the quantity the measurement sees: the motors' sum (ESC truth) or the battery current
    ci = c_motors if chosen == "esc" else c_battery
    if problem:
        notes.append(f"replay stopped early: {problem}")
    if len(pt) == 0:
        raise InputError(f"{flight.source}: the monitor made no prediction from this log")

    # battery current, at the measurement times of the validated part
    mt, mi = _measured_current(flight, chosen)
    in_fit = (mt >= fit_window[0]) & (mt <= fit_window[1]) if fit_window else None
    in_val = (mt >= window[0]) & (mt <= window[1])
    base_t = mt[in_fit] if in_fit is not None else mt[in_val]
    base_i = mi[in_fit] if in_fit is not None else mi[in_val]
    span = float(base_t[-1] - base_t[0]) if len(base_t) > 1 else 0.0
    mean_i = float(_cumulative(base_t, base_i)[-1] / span) if span > 0 else float(np.mean(base_i))
    baseline_name = (
        f"mean measured current of the fit window, {mean_i:.2f} A"
        if fit_window
        else f"mean measured current of the validated part itself, {mean_i:.2f} A (in-sample)"
    )
    model_i_at = _hold(mt[in_val], ct, ci)
    current = Comparison(
        "battery current",
        "A",
        ErrorFigures.of(model_i_at - mi[in_val]),
        ErrorFigures.of(mean_i - mi[in_val]),
        baseline_name,
        float(mi[in_val][-1]) if np.any(in_val) else None,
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
    consumed = Comparison(
        "consumed charge over the validated part",
        "As",
        ErrorFigures.of(model_q - measured_q),
        ErrorFigures.of(base_q - measured_q),
        f"{baseline_name} x elapsed time",
        float(measured_q[-1]),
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
        remaining = Comparison(
            "remaining flight time",
            "s",
            ErrorFigures.of((pr[grid] - truth_rem)[ok]),
            ErrorFigures.of((base_rem - truth_rem)[ok]),
            f"remaining charge / {BASELINE_AVERAGE_S:g} s moving average of the measured current",
            float(truth_rem[ok][-1]) if np.any(ok) else None,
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


def _replay(
    flight: FlightData, mon: EnergyMonitor, pole_pairs: int, freeze_at_s: float | None = None
) -> tuple[tuple[FloatArray, FloatArray, FloatArray], tuple[FloatArray, FloatArray], str | None]:
    """Drive the monitor through the log as replay does; keep the model's motor-current sum
    and battery current after every rotor sample, and the remaining time it predicts."""
    from uav_energy.errors import LogFormatError
    from uav_energy.mavlink.decode import Decoder
    from uav_energy.samples import RotorSample
    from uav_energy.sources.replay import ReplaySource

    currents: list[tuple[float, float, float]] = []
    preds: list[tuple[float, float]] = []
    problem = None
    src = ReplaySource(flight.mcap_path, decoder=Decoder(pole_pairs=pole_pairs))
    try:
        for item in src:
            for s in item.samples:
                if freeze_at_s is not None and (s.time_ns - flight.start_ns) / 1e9 > freeze_at_s:
                    mon.adaptation.frozen = True
                e = mon.update(s)
                if isinstance(s, RotorSample) and s.first_index == 0:
                    t = (s.time_ns - flight.start_ns) / 1e9
                    currents.append((t, float(np.sum(mon.currents)), mon.discharge_a))
                if e is not None:
                    p = e.prediction
                    rem = p.remaining_flight_time_s
                    t = (p.time_ns - flight.start_ns) / 1e9
                    preds.append((t, math.nan if rem is None else rem))
    except LogFormatError as err:
        problem = str(err)
    finally:
        src.close()
    c = np.array(currents, dtype=float).reshape(-1, 3)
    q = np.array(preds, dtype=float).reshape(-1, 2)
    return (c[:, 0], c[:, 1], c[:, 2]), (q[:, 0], q[:, 1]), problem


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
        }

    return {
        "source": v.source,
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
    out += [f"  {n}" for n in v.notes]
    out.append(f"{'':<42}{'physics model':>16}{'current-only baseline':>24}")
    for c in (v.current, v.consumed, v.remaining):
        if c is None:
            continue
        out.append(f"{c.quantity} ({c.unit}); baseline: {c.baseline_name}")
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
            out.append(f"  {label:<40}{m:>16.4g}{bl:>24.4g}{extra}")
    if v.remaining is None:
        out.append(v.remaining_note)
    else:
        out.append(f"  ({v.remaining_note})")
    return out
