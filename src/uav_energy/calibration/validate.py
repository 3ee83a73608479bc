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

from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from uav_energy.calibration.calibrate import CalibrationResult, calibrate
from uav_energy.calibration.checks import (
    TruthChoice,
    not_the_vehicles_current,
    require_calibratable,
    resolve_truth,
)
from uav_energy.calibration.command_checks import command_warnings
from uav_energy.calibration.comparisons import compare
from uav_energy.calibration.dataset import FlightData, load_flight
from uav_energy.calibration.plausibility import power_check
from uav_energy.calibration.trace import trace_monitor
from uav_energy.calibration.validation_result import (
    ValidationResult,
)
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
EMPTY_FRACTION = 0.01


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
    empty_s, remaining_note = _empty_time_s(flight)
    cap = sum(p.battery.capacity_as for p in mon.bank.packs)
    compared = compare(
        flight,
        trace,
        truth=chosen,
        rung_used=used,
        untrusted=untrusted,
        window=window,
        fit_window=fit_window,
        start_charge_as=cap if soc is None else cap - vehicle.battery.capacity_as * (1.0 - soc),
        empty_s=empty_s,
    )
    notes.append(f"measured consumed charge: {compared.consumed_source}")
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
        current=compared.current,
        consumed=compared.consumed,
        remaining=compared.remaining,
        remaining_note=remaining_note,
        notes=tuple(notes),
        series=compared.series,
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
