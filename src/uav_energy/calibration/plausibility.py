"""Can the measured current be what the rotor speeds draw? A power check.

The electrical power the log measured, V x I of the fitted current (the pack voltage times
the battery current, or each ESC's voltage times its current), is set against the
mechanical power the profile's motor model demands at the logged rotor speeds: the load
torque of eq. current at steady speed, T_f + D_f v + kappa_0 v^2 (the propeller's drag and
the motor's friction and damping, with the profile's constants, :mod:`uav_energy.model.motor`),
times v, summed over the spinning rotors. Their ratio over the flight, mechanical /
electrical, is the drive efficiency the log and the profile imply together:

- above 1 is impossible (the rotors would deliver more than the pack gives): the current
  reads low, or the profile's rotors are harder to turn than the vehicle's;
- below :data:`EFFICIENCY_FLOOR` is implausible: the current reads high (a mis-scaled current
  sensor: Betaflight's scale 80 where 400 is usual reads 5x high), or the profile's rotors are
  easier to turn than the vehicle's (a smaller propeller than the vehicle has).

What it can honestly judge: the mechanical side is the *profile's*. With the built-in preset
(Table I, a Phantom 2 with 9.4" propellers) and another vehicle, a ratio far from plausible
says the preset is not this vehicle as much as it says the sensor is wrong; the sentence
says which profile it assumed. With the user's own profile (their propeller and motor) it
judges the sensor. Checked twice: with the base profile (is the log consistent with it?) and
with the fitted one (is the fitted model physical?), where it also checks the back-EMF
against the supply and the avionics current's share of the battery current.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from uav_energy.calibration.checks import Truth
from uav_energy.calibration.dataset import FlightData
from uav_energy.model.params import PRESETS, RPM_PER_RAD_S, MotorParams, VehicleParams

FloatArray = NDArray[np.float64]

EFFICIENCY_FLOOR = 0.3
"""Lowest plausible mechanical/electrical ratio of a multirotor drive. An ESC converts at
0.85-0.97 and a brushless outrunner at 0.6-0.9 near its working point, so ESC x motor is
0.5-0.85 in flight and falls towards 0.3-0.4 only at very light load, far below the motor's
rated current (the motor's own losses, copper and iron, dominate there). The check's
electrical power also carries whatever else the pack feeds (avionics, a few per cent of a
multirotor's flight power), which lowers the ratio a little more. Below 0.3 the power the
log measured cannot go into turning these rotors at these speeds."""
AVIONICS_SHARE_CEILING = 0.25
"""A flight controller, receiver, companion computer, gimbal and camera draw some 5-50 W;
against a multirotor's flight power (hundreds of W to kW) that is rarely more than ~10% of
the battery current. An 'avionics current' above a quarter of it is more likely a current
the ESCs do not report (they read low) or a load the model does not know."""

Verdict = Literal["ok", "above 1", "below floor", "unknown"]


@dataclass(frozen=True)
class PowerCheck:
    """Drive efficiency implied by a log and a profile (see the module docstring)."""

    profile: str
    """"base" or "fitted"."""
    profile_name: str
    preset: str | None
    """The built-in preset whose motor the profile has (None: the user's own motor)."""
    truth: Truth
    samples: int
    electrical_power_w: float
    """Mean V x I of the measured current over the samples."""
    mechanical_power_w: float
    """Mean load torque x speed of the profile's rotors at the logged speeds."""
    efficiency: float
    verdict: Verdict
    current_scale: float | None
    """The factor by which the measured current would have to be scaled to be plausible:
    at least this (above 1), at most this (below the floor); None when plausible."""
    voltage_note: str
    kv_rpm_per_v: float
    """The profile's motor kV (kappa_T = kappa_E), which scales the fitted torques."""

    @property
    def plausible(self) -> bool:
        return self.verdict in ("ok", "unknown")

    def sentence(self) -> str:
        current = "the battery current" if self.truth == "battery" else "the ESC currents"
        figures = (
            f"drive efficiency {self.efficiency:.3g} = mechanical {self.mechanical_power_w:.4g} W "
            f"(the {self.profile} profile's load torque x speed at the logged rotor speeds) / "
            f"electrical {self.electrical_power_w:.4g} W (V x I of {current}, {self.samples} "
            f"samples{self.voltage_note})"
        )
        if self.verdict == "unknown":
            return f"power check ({self.profile} profile): not possible: {self.voltage_note}"
        if self.verdict == "ok":
            caveat = (
                f", with the built-in {self.preset} preset's propeller and motor (not "
                "necessarily this vehicle's: give its profile with --profile to judge the sensor)"
                if self.preset is not None and self.profile == "base"
                else ""
            )
            return (
                f"power check ({self.profile} profile): {figures}: plausible "
                f"({EFFICIENCY_FLOOR:g} to 1){caveat}"
            )
        if self.verdict == "above 1":
            what = (
                f"above 1, impossible: {current} would have to be scaled by at least "
                f"x{self.current_scale:.3g}"
            )
        else:
            what = (
                f"below the {EFFICIENCY_FLOOR:g} a multirotor drive rarely falls under: "
                f"{current} would have to be scaled by at most x{self.current_scale:.3g}"
            )
        if self.profile == "fitted":
            lo, hi = self.kv_rpm_per_v * self.efficiency, self.kv_rpm_per_v * self.efficiency
            hi /= EFFICIENCY_FLOOR
            assumes = (
                "; current alone fits only the ratios x/kappa_T, so the fitted torques scale "
                f"with kappa_T, the base profile's (kV {self.kv_rpm_per_v:.0f} rpm/V): a motor "
                f"of about {lo:.0f}-{hi:.0f} rpm/V would make them plausible (give the motor's "
                "kv_rpm_per_v in --profile), else the current sensor is mis-scaled"
            )
        elif self.preset is not None:
            assumes = (
                f"; this assumes the built-in {self.preset} preset's propeller and motor (no "
                "--profile of this vehicle): a factor far from 1 may mean the preset is not this "
                "vehicle OR the current sensor is mis-scaled"
            )
        else:
            assumes = (
                f"; with the motor of profile {self.profile_name!r}: a mis-scaled current sensor, "
                "or the profile's propeller and motor constants are not this vehicle's"
            )
        head = (
            f"WARNING: {current} cannot be what the rotor speeds draw"
            if self.profile == "base"
            else "WARNING: the fitted model is not physical"
        )
        return f"{head}: {figures}, {what}{assumes}"


def preset_of(motor: MotorParams) -> str | None:
    """The name of the built-in preset whose motor this is, if any."""
    for name, preset in PRESETS.items():
        if preset.motor == motor:
            return name
    return None


def _interp(t: FloatArray, ts: FloatArray, ys: FloatArray) -> FloatArray:
    ok = np.isfinite(ys)
    if np.count_nonzero(ok) < 2:
        return np.full(len(t), np.nan)
    return np.interp(t, ts[ok], ys[ok])


def _steady_shaft_power_w(motor: MotorParams, speeds: FloatArray) -> FloatArray:
    """Sum over rotors of (T_f + D_f v + kappa_0 v^2) v for spinning rotors (eq. current's
    load torque at dv/dt = 0: the inertial part averages out over a flight)."""
    v = np.where(np.isfinite(speeds) & (speeds > 0), speeds, 0.0)
    torque = (
        motor.friction_torque_n_m
        + motor.viscous_damping_n_m_s_rad * v
        + motor.drag_coefficient_n_m_s2_rad2 * v * v
    )
    return np.sum(np.where(v > 0, torque * v, 0.0), axis=-1)


def _electrical_and_speeds(
    f: FlightData, truth: Truth, nominal_v: float, less_a: float
) -> tuple[FloatArray, FloatArray, int]:
    """(V x I per sample, rotor speeds per sample (m, 4), samples on the nominal voltage)."""
    r, b = f.rotors, f.battery
    t0, t1 = f.rotor_span_s
    if truth == "battery":
        assert b is not None
        m = np.isfinite(b.current_a) & (b.time_s >= t0) & (b.time_s <= t1)
        t = b.time_s[m]
        volts = b.voltage_v[m] if b.has_voltage else np.full(len(t), np.nan)
        nominal = ~np.isfinite(volts)
        volts = np.where(nominal, nominal_v, volts)
        speeds = np.column_stack([_interp(t, r.time_s, r.speeds_rad_s[:, k]) for k in range(4)])
        return volts * (b.current_a[m] - less_a), speeds, int(np.count_nonzero(nominal))
    known = np.any(np.isfinite(r.currents_a), axis=1)
    t = r.time_s[known]
    i = np.where(np.isfinite(r.currents_a[known]), r.currents_a[known], 0.0)
    u = r.voltages_v[known]
    if b is not None and b.has_voltage:
        pack = _interp(t, b.time_s, b.voltage_v)[:, None]
    else:
        pack = np.full((len(t), 1), np.nan)
    u = np.where(np.isfinite(u) & (u > 0), u, pack)
    nominal = ~np.isfinite(u)
    u = np.where(nominal, nominal_v, u)
    return np.sum(u * i, axis=1), r.speeds_rad_s[known], int(np.count_nonzero(np.any(nominal, 1)))


def power_check(
    flights: list[FlightData],
    vehicle: VehicleParams,
    truth: Truth,
    profile: str,
    less_avionics: bool = False,
) -> PowerCheck:
    """The drive efficiency the logs imply with ``vehicle``'s motor (module docstring).
    ``less_avionics``: the battery current less ``vehicle``'s avionics current (what its
    motors draw: the fitted model's own split)."""
    less_a = vehicle.avionics.current_a if less_avionics and truth == "battery" else 0.0
    elec: list[FloatArray] = []
    mech: list[FloatArray] = []
    on_nominal = 0
    for f in flights:
        p, speeds, n_nom = _electrical_and_speeds(
            f, truth, vehicle.battery.nominal_voltage_v, less_a
        )
        ok = np.isfinite(p) & np.all(np.isfinite(speeds) | (speeds <= 0), axis=1)
        elec.append(p[ok])
        mech.append(_steady_shaft_power_w(vehicle.motor, speeds[ok]))
        on_nominal += n_nom
    kv = RPM_PER_RAD_S / vehicle.motor.torque_constant_n_m_a
    e = np.concatenate(elec) if elec else np.zeros(0)
    w = np.concatenate(mech) if mech else np.zeros(0)
    note = f", less the avionics current {less_a:.3g} A" if less_a else ""
    if on_nominal:
        note += (
            f"; {on_nominal} at the nominal {vehicle.battery.nominal_voltage_v:g} V (no voltage "
            "logged)"
        )
    e_mean = float(np.mean(e)) if len(e) else math.nan
    w_mean = float(np.mean(w)) if len(w) else math.nan
    if not (len(e) and e_mean > 0):
        return PowerCheck(
            profile, vehicle.name, preset_of(vehicle.motor), truth, len(e), e_mean, w_mean,
            math.nan, "unknown", None, "the measured current gives no positive power", kv,
        )  # fmt: skip
    eff = w_mean / e_mean
    if eff > 1.0:
        verdict: Verdict = "above 1"
        scale: float | None = eff
    elif eff < EFFICIENCY_FLOOR:
        verdict, scale = "below floor", eff / EFFICIENCY_FLOOR
    else:
        verdict, scale = "ok", None
    return PowerCheck(
        profile, vehicle.name, preset_of(vehicle.motor), truth, len(e), e_mean, w_mean, eff,
        verdict, scale, note, kv,
    )  # fmt: skip


@dataclass(frozen=True)
class RangeCheck:
    """One physical-range finding on the fitted model ("" message: within range)."""

    name: str
    value: float
    limit: float
    message: str

    @property
    def ok(self) -> bool:
        return not self.message


def back_emf_check(flights: list[FlightData], vehicle: VehicleParams) -> RangeCheck:
    """kappa_E v at the fastest logged speeds (99th percentile) against the supply (the pack's
    median voltage): a motor cannot turn faster than its no-load speed kV x V."""
    speeds = np.concatenate([f.rotors.speeds_rad_s.ravel() for f in flights])
    speeds = speeds[np.isfinite(speeds) & (speeds > 0)]
    packs = [
        f.battery.voltage_v[np.isfinite(f.battery.voltage_v)]
        for f in flights
        if f.battery is not None and f.battery.has_voltage
    ]
    supply = float(np.median(np.concatenate(packs))) if packs else vehicle.battery.nominal_voltage_v
    if len(speeds) == 0:
        return RangeCheck("back_emf_v", math.nan, supply, "")
    fast = float(np.percentile(speeds, 99))
    k_e = vehicle.motor.back_emf_constant_v_s_rad
    emf = k_e * fast
    if emf <= supply:
        return RangeCheck("back_emf_v", emf, supply, "")
    kv = RPM_PER_RAD_S / k_e
    return RangeCheck(
        "back_emf_v",
        emf,
        supply,
        f"WARNING: the profile's motor cannot turn this fast on this pack: back-EMF kappa_E v = "
        f"{emf:.3g} V at {fast * RPM_PER_RAD_S:.0f} rpm (99th percentile) exceeds the "
        f"{supply:.3g} V supply; its kV {kv:.0f} rpm/V is too high for this vehicle (give the "
        "motor's kv_rpm_per_v in --profile) or the rotor speed is scaled (--pole-pairs)",
    )


def avionics_share_check(avionics_a: float, battery_mean_a: float) -> RangeCheck:
    """The fitted avionics current as a share of the mean battery current."""
    if not (battery_mean_a > 0 and avionics_a > 0):
        return RangeCheck("avionics_share", 0.0, AVIONICS_SHARE_CEILING, "")
    share = avionics_a / battery_mean_a
    if share <= AVIONICS_SHARE_CEILING:
        return RangeCheck("avionics_share", share, AVIONICS_SHARE_CEILING, "")
    return RangeCheck(
        "avionics_share",
        share,
        AVIONICS_SHARE_CEILING,
        f"WARNING: the fitted avionics current {avionics_a:.3g} A is {100 * share:.0f}% of the "
        f"battery current ({battery_mean_a:.3g} A on average); avionics rarely draw more than "
        f"~10% ({100 * AVIONICS_SHARE_CEILING:.0f}% at most is plausible): more likely the ESC "
        "currents read low, or the pack feeds a load the model does not know",
    )


def fit_quality_check(r_squared: float, rms_a: float, mean_a: float) -> RangeCheck:
    """A fit that follows the measured current worse than its mean (R^2 < 0): what the base
    profile could not be moved from (its unidentified terms fixed far from this vehicle)."""
    if not (math.isfinite(r_squared) and r_squared < 0):
        return RangeCheck("current_fit_r_squared", r_squared, 0.0, "")
    return RangeCheck(
        "current_fit_r_squared",
        r_squared,
        0.0,
        f"WARNING: the fitted model does not follow the measured current: R^2 {r_squared:.3g} "
        f"(residual RMS {rms_a:.3g} A against a mean of {mean_a:.3g} A); the terms it could not "
        "identify keep base values far from this vehicle's (give a base profile nearer the "
        "vehicle with --profile)",
    )


def check_dict(c: PowerCheck) -> dict[str, Any]:
    return {
        "profile": c.profile,
        "profile_name": c.profile_name,
        "assumes_preset": c.preset,
        "truth": c.truth,
        "samples": c.samples,
        "electrical_power_w": c.electrical_power_w,
        "mechanical_power_w": c.mechanical_power_w,
        "efficiency": c.efficiency,
        "efficiency_floor": EFFICIENCY_FLOOR,
        "verdict": c.verdict,
        "plausible": c.plausible,
        "current_scale": c.current_scale,
        "sentence": c.sentence(),
    }
