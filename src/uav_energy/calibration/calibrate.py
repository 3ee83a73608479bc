"""Calibrate a vehicle profile to a real airframe from its own logs.

:func:`calibrate` takes one or more :class:`~uav_energy.calibration.dataset.FlightData` of
the same vehicle and a base profile, refuses logs that cannot be fitted
(:mod:`~uav_energy.calibration.checks`), fits the motor model
(:mod:`~uav_energy.calibration.fit_motor`) and what the log says about the pack
(:mod:`~uav_energy.calibration.fit_pack`), and returns a :class:`CalibrationResult` whose
``vehicle`` is the base with every identified value replaced (write it with
:func:`uav_energy.model.params.dumps_profile`). What the data cannot identify keeps the
base value and is reported as such.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from uav_energy.calibration.checks import (
    MIN_SAMPLES,
    CurrentAgreement,
    Truth,
    VoltageRole,
    current_agreement,
    esc_voltage_role,
    require_calibratable,
    resolve_truth,
)
from uav_energy.calibration.dataset import FlightData, load_flight
from uav_energy.calibration.fit_motor import MotorCalibration, calibrate_motor
from uav_energy.calibration.fit_pack import PackCalibration, calibrate_pack
from uav_energy.errors import InputError
from uav_energy.model.params import PHANTOM2_E300, VehicleParams


@dataclass(frozen=True)
class CalibrationResult:
    sources: tuple[str, ...]
    truth: Truth
    truth_requested: bool
    motor: MotorCalibration
    pack: PackCalibration
    agreement: CurrentAgreement | None
    voltage_role: VoltageRole
    base: VehicleParams
    vehicle: VehicleParams
    rotor_data_s: float
    """Seconds of rotor data fitted (summed over the logs)."""
    window_s: tuple[float, float] | None = None
    """The part of a single log fitted, when only part was (held-out validation)."""
    pack_count_note: str = ""


def calibrate(
    flights: list[FlightData],
    base: VehicleParams = PHANTOM2_E300,
    *,
    truth: str | None = None,
    half_window_s: float | None = None,
    name: str | None = None,
    window_s: tuple[float, float] | None = None,
) -> CalibrationResult:
    """Fit ``base`` to ``flights`` (see the module docstring)."""
    if not flights:
        raise InputError("calibration needs at least one log")
    for f in flights:
        require_calibratable(f)
    chosen = resolve_truth(flights, truth)
    motor = calibrate_motor(flights, base.motor, chosen, half_window_s)
    if len(motor.points) < MIN_SAMPLES:
        what = "ESC samples of driven rotors" if chosen == "esc" else "battery samples"
        raise InputError(
            f"{flights[0].source}: too short to calibrate with --truth {chosen}: "
            f"{len(motor.points)} {what} within the rotor data (needs >= {MIN_SAMPLES})",
            hint="give a longer log, or several logs of the same vehicle",
        )
    pack = calibrate_pack(flights, base.battery)
    counts = [f.battery_count for f in flights if f.battery_count > 0]
    if counts:
        pack_count = max(counts)
        pack_note = f"pack count {pack_count}: the distinct battery ids the log reports"
    else:
        pack_count = base.pack_count
        pack_note = f"pack count {pack_count}: the base profile's (the log names no battery id)"
    label = name or f"{Path(flights[0].source).stem}-calibrated"
    vehicle = replace(
        base, name=label, motor=motor.motor, battery=pack.battery, pack_count=pack_count
    )
    span = sum(f.rotor_span_s[1] - f.rotor_span_s[0] for f in flights)
    return CalibrationResult(
        sources=tuple(f.source for f in flights),
        truth=chosen,
        truth_requested=truth is not None,
        motor=motor,
        pack=pack,
        agreement=current_agreement(flights),
        voltage_role=esc_voltage_role(flights),
        base=base,
        vehicle=vehicle,
        rotor_data_s=span,
        window_s=window_s,
        pack_count_note=pack_note,
    )


def calibrate_logs(
    paths: list[str | Path],
    base: VehicleParams = PHANTOM2_E300,
    *,
    truth: str | None = None,
    half_window_s: float | None = None,
    pole_pairs: int = 1,
) -> CalibrationResult:
    """:func:`calibrate` on logs given by path (any format the project reads)."""
    flights = [load_flight(p, pole_pairs=pole_pairs) for p in paths]
    return calibrate(flights, base, truth=truth, half_window_s=half_window_s)
