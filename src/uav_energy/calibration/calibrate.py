"""Calibrate a vehicle profile to a real airframe from its own logs.

:func:`calibrate` takes one or more :class:`~uav_energy.calibration.dataset.FlightData` of
the same vehicle and a base profile, refuses logs that cannot be fitted
(:mod:`~uav_energy.calibration.checks`), fits the motor model
(:mod:`~uav_energy.calibration.fit_motor`) and what the log says about the pack
(:mod:`~uav_energy.calibration.fit_pack`), checks that the measured current can be what
the rotor speeds draw, with the base profile and with the fitted one
(:mod:`~uav_energy.calibration.plausibility`), and returns a :class:`CalibrationResult` whose
``vehicle`` is the base with every identified value replaced (write it with
:func:`uav_energy.profile_file.dumps_profile`). What the data cannot identify keeps the
base value and is reported as such.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

from uav_energy.calibration.checks import (
    MIN_SAMPLES,
    CurrentAgreement,
    Truth,
    TruthChoice,
    VoltageRole,
    current_agreement,
    esc_voltage_role,
    require_calibratable,
    resolve_truth,
)
from uav_energy.calibration.dataset import FlightData, load_flight
from uav_energy.calibration.fit_motor import MotorCalibration, calibrate_motor
from uav_energy.calibration.fit_pack import PackCalibration, calibrate_pack
from uav_energy.calibration.plausibility import (
    PowerCheck,
    RangeCheck,
    avionics_share_check,
    back_emf_check,
    fit_quality_check,
    power_check,
)
from uav_energy.errors import InputError

if TYPE_CHECKING:
    from uav_energy.importers.field_map import FieldMap
from uav_energy.model.params import PHANTOM2_E300, VehicleParams


@dataclass(frozen=True)
class CalibrationResult:
    sources: tuple[str, ...]
    truth: Truth
    truth_requested: bool
    truth_reason: str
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
    power_check: PowerCheck | None = None
    """The measured current against the base profile's rotors at the logged speeds."""
    fitted_power_check: PowerCheck | None = None
    """The same with the fitted profile (None: no motor term was identified, the fitted
    motor is the base's)."""
    range_checks: tuple[RangeCheck, ...] = ()
    """The fitted model against physical ranges (back-EMF vs supply, avionics share)."""

    @property
    def warnings(self) -> list[str]:
        """One line each: what in the log or the fitted model is not physical."""
        out = [c.sentence() for c in (self.power_check, self.fitted_power_check) if c]
        out = [line for line in out if line.startswith("WARNING")]
        return out + [c.message for c in self.range_checks if not c.ok]


def calibrate(
    flights: list[FlightData],
    base: VehicleParams = PHANTOM2_E300,
    *,
    truth: str | TruthChoice | None = None,
    half_window_s: float | None = None,
    name: str | None = None,
    window_s: tuple[float, float] | None = None,
) -> CalibrationResult:
    """Fit ``base`` to ``flights`` (see the module docstring)."""
    if not flights:
        raise InputError("calibration needs at least one log")
    for f in flights:
        require_calibratable(f)
    choice = truth if isinstance(truth, TruthChoice) else resolve_truth(flights, truth)
    chosen = choice.truth
    motor = calibrate_motor(
        flights, base.motor, chosen, half_window_s, base_offset_a=base.avionics.current_a
    )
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
    avionics = base.avionics
    offset = motor.offset.estimate
    if offset is not None and offset.identified:
        avionics = replace(avionics, current_a=offset.value)
    vehicle = replace(
        base,
        name=label,
        motor=motor.motor,
        battery=pack.battery,
        avionics=avionics,
        pack_count=pack_count,
    )
    mean_a = float(motor.points.current_a.mean()) if len(motor.points) else 0.0
    ranges = [
        fit_quality_check(motor.current.r_squared, motor.current.rms, mean_a),
        back_emf_check(flights, vehicle),
    ]
    if chosen == "battery":
        ranges.append(avionics_share_check(vehicle.avionics.current_a, mean_a))
    span = sum(f.rotor_span_s[1] - f.rotor_span_s[0] for f in flights)
    return CalibrationResult(
        sources=tuple(f.source for f in flights),
        truth=chosen,
        truth_requested=choice.requested,
        truth_reason=choice.reason,
        motor=motor,
        pack=pack,
        agreement=current_agreement(flights),
        voltage_role=esc_voltage_role(flights),
        base=base,
        vehicle=vehicle,
        rotor_data_s=span,
        window_s=window_s,
        pack_count_note=pack_note,
        power_check=power_check(flights, base, chosen, "base"),
        # nothing of the motor identified: the fitted check would repeat the base one
        fitted_power_check=None
        if vehicle.motor == base.motor
        else power_check(flights, vehicle, chosen, "fitted", less_avionics=True),
        range_checks=tuple(ranges),
    )


def calibrate_logs(
    paths: list[str | Path],
    base: VehicleParams = PHANTOM2_E300,
    *,
    truth: str | None = None,
    half_window_s: float | None = None,
    pole_pairs: int = 1,
    field_map: FieldMap | None = None,
) -> CalibrationResult:
    """:func:`calibrate` on logs given by path (any format the project reads; ULogs' own
    topics through ``field_map``)."""
    flights = [load_flight(p, pole_pairs=pole_pairs, field_map=field_map) for p in paths]
    return calibrate(flights, base, truth=truth, half_window_s=half_window_s)
