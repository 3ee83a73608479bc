"""What a log supports, before anything is fitted: refusals for logs that cannot be
calibrated, and the evidence a fit report states (ESC vs battery current, what the ESC
voltage is).

A refusal is an :class:`~uav_energy.errors.InputError` (exit code 2) with one line saying
what is missing and what would do: a fit of noise is never returned.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from uav_energy.calibration.dataset import FlightData
from uav_energy.errors import InputError

Truth = Literal["esc", "battery"]
TRUTHS: tuple[Truth, ...] = ("esc", "battery")

MIN_DURATION_S = 10.0
MIN_SAMPLES = 50
MIN_SPEED_VARIATION = 0.01
"""Relative standard deviation of the rotor speed below which nothing can be fitted."""
ONE_PACK_SHARE = 0.95
DISCHARGING = 0.1
"""A multi-pack log's battery current is the vehicle's where its pack discharges (above 10%
of its median) at >= 95% of the samples: that pack powers the whole flight."""
DISAGREEMENT = 0.10
"""ESC and battery currents 'disagree' when their means differ by more than 10%."""


def check_truth(truth: str) -> Truth:
    if truth not in TRUTHS:
        raise InputError(f"--truth {truth!r}: must be one of {', '.join(TRUTHS)}")
    return truth  # type: ignore[return-value]


@dataclass(frozen=True)
class TruthChoice:
    """The current the fit is judged on, and why (the report prints ``reason``)."""

    truth: Truth
    requested: bool
    reason: str


def not_the_vehicles_current(flight: FlightData) -> str | None:
    """Why the log's battery current is not what the vehicle draws (None: it is). The
    battery series is one pack's (BATTERY_STATUS of battery 0): with several packs it is the
    vehicle's only while that pack powers the whole flight, i.e. while it discharges."""
    b = flight.battery
    if b is None or not b.has_current:
        return "the log has no battery current"
    if flight.battery_count <= 1:
        return None
    t0, t1 = flight.rotor_span_s
    i = b.current_a[np.isfinite(b.current_a) & (b.time_s >= t0) & (b.time_s <= t1)]
    if len(i) == 0:
        return "the log has no battery current while the rotors turn"
    share = float(np.mean(i > DISCHARGING * np.median(i)))
    if share >= ONE_PACK_SHARE:
        return None
    return (
        f"the log's battery current is one pack's of {flight.battery_count} and it powers the "
        f"flight for only {100 * share:.0f}% of the battery samples (the packs hand over)"
    )


def resolve_truth(flights: list[FlightData], requested: str | None) -> TruthChoice:
    """``requested``, or the default: the battery current where every log has the vehicle's
    (the monitor predicts the battery current and is judged on it: the motors and whatever
    else the pack feeds), else the ESC currents (the motors alone)."""
    if requested is None:
        why_not = [w for w in (not_the_vehicles_current(f) for f in flights) if w]
        if not why_not:
            return TruthChoice(
                "battery",
                False,
                "default: the monitor predicts the battery current and is judged on it "
                "(the motors and the rest of the vehicle); --truth esc fits the motors alone",
            )
        if all(f.rotors.has_current for f in flights):
            return TruthChoice(
                "esc",
                False,
                f"default: {why_not[0]}, so the ESC currents (the motors alone; the "
                "avionics current stays the base profile's)",
            )
        if all(f.battery is not None and f.battery.has_current for f in flights):
            return TruthChoice(
                "battery",
                False,
                f"default: the log has no ESC current, so the battery current, although "
                f"{why_not[0]}",
            )
        raise InputError(
            "the logs have neither a battery current in every log nor ESC currents in every "
            "log: there is no one current to fit them all to",
            hint="calibrate the logs separately, or give only logs with the same data",
        )
    truth = check_truth(requested)
    for f in flights:
        if truth == "esc" and not f.rotors.has_current:
            raise InputError(
                f"{f.source}: --truth esc, but the log has no ESC current "
                "(its ESC messages carry rotor speed only)",
                hint="use --truth battery to fit the battery current",
            )
        if truth == "battery" and (f.battery is None or not f.battery.has_current):
            raise InputError(
                f"{f.source}: --truth battery, but the log has no battery current",
                hint="use --truth esc to fit the ESC currents",
            )
    reason = (
        "as asked: the motors alone (the avionics current stays the base profile's)"
        if truth == "esc"
        else "as asked: the motors and the rest of the vehicle"
    )
    return TruthChoice(truth, True, reason)


def require_calibratable(flight: FlightData, what: str = "calibration") -> None:
    """Raise a one-line :class:`InputError` when ``flight`` cannot be fitted: no rotor
    speed, no electrical data, too short, or a constant rotor speed."""
    src = flight.source
    r = flight.rotors
    if not r.has_speed:
        raise InputError(
            f"{src}: no rotor speed in this log (no ESC telemetry, ESC_STATUS or RPM data); "
            f"{what} needs rotor speeds to drive the motor model",
            hint="log ESC telemetry with rpm (ArduPilot: ESC telemetry or RPM; PX4: esc_status)",
        )
    has_battery = flight.battery is not None and flight.battery.has_current
    if not (r.has_current or has_battery):
        raise InputError(
            f"{src}: no electrical data in this log (neither ESC current nor battery current); "
            f"{what} needs a measured current to fit",
            hint="log ESC current or BATTERY_STATUS/SYS_STATUS with a current sensor",
        )
    spinning = np.isfinite(r.speeds_rad_s) & (r.speeds_rad_s > 0)
    rows = np.any(spinning, axis=1)
    span = float(r.time_s[rows][-1] - r.time_s[rows][0]) if rows.any() else 0.0
    points = int(np.count_nonzero(spinning))
    if span < MIN_DURATION_S or points < MIN_SAMPLES:
        raise InputError(
            f"{src}: too short to calibrate: {span:.1f} s and {points} rotor samples with the "
            f"rotors spinning (needs >= {MIN_DURATION_S:g} s and >= {MIN_SAMPLES} samples)",
            hint="give a longer log, or several logs of the same vehicle",
        )
    v = r.speeds_rad_s[spinning]
    variation = float(np.std(v) / np.mean(v))
    if variation < MIN_SPEED_VARIATION:
        raise InputError(
            f"{src}: the rotor speed is constant ({np.mean(v):.1f} rad/s, relative spread "
            f"{100 * variation:.2f}% < {100 * MIN_SPEED_VARIATION:g}%): there is no variation "
            "to fit the motor model to",
            hint="calibrate on a flight with climbs, turns or speed changes",
        )


@dataclass(frozen=True)
class CurrentAgreement:
    """ESC current sum against the battery current, at the battery's sample times."""

    samples: int
    esc_sum_mean_a: float
    battery_mean_a: float
    ratio: float
    """battery / ESC sum (means)."""
    offset_a: float
    slope: float
    """battery = offset + slope x ESC sum (least squares)."""
    r_squared: float

    @property
    def disagree(self) -> bool:
        return not (abs(self.ratio - 1.0) <= DISAGREEMENT)

    def sentence(self, truth: Truth) -> str:
        if not self.disagree:
            return (
                f"ESC and battery currents agree: the ESC currents sum to {self.esc_sum_mean_a:.1f} A "
                f"on average, the battery reads {self.battery_mean_a:.1f} A (ratio {self.ratio:.2f})"
            )
        used = (
            "the ESC currents (--truth esc: the motors alone); --truth battery fits the battery "
            "current, with the gap as the avionics current"
            if truth == "esc"
            else "the battery current (--truth battery), with the gap to the ESC sum as the "
            "avionics current; --truth esc fits the ESC currents (the motors alone)"
        )
        return (
            f"ESC and battery currents DISAGREE: the ESC currents sum to "
            f"{self.esc_sum_mean_a:.1f} A on average while the battery reads "
            f"{self.battery_mean_a:.1f} A at the same times (ratio {self.ratio:.2f}; battery = "
            f"{self.offset_a:.1f} A + {self.slope:.2f} x ESC sum, R^2 {self.r_squared:.2f}, "
            f"{self.samples} samples). The fit uses {used}"
        )


def _esc_sum_at(flight: FlightData, times: np.ndarray) -> np.ndarray:
    r = flight.rotors
    total = np.nansum(np.where(np.isfinite(r.currents_a), r.currents_a, 0.0), axis=1)
    return np.interp(times, r.time_s, total)


def current_agreement(flights: list[FlightData]) -> CurrentAgreement | None:
    """None when the logs do not have both ESC and battery current."""
    esc: list[np.ndarray] = []
    bat: list[np.ndarray] = []
    for f in flights:
        b = f.battery
        if b is None or not b.has_current or not f.rotors.has_current or len(f.rotors) < 2:
            continue
        t0, t1 = f.rotor_span_s
        m = np.isfinite(b.current_a) & (b.time_s >= t0) & (b.time_s <= t1)
        esc.append(_esc_sum_at(f, b.time_s[m]))
        bat.append(b.current_a[m])
    if not esc:
        return None
    e, i = np.concatenate(esc), np.concatenate(bat)
    if len(e) < 3:
        return None
    design = np.column_stack([np.ones_like(e), e])
    coef = np.linalg.lstsq(design, i, rcond=None)[0]
    resid = i - design @ coef
    sst = float(np.sum((i - i.mean()) ** 2))
    return CurrentAgreement(
        samples=len(e),
        esc_sum_mean_a=float(e.mean()),
        battery_mean_a=float(i.mean()),
        ratio=float(i.mean() / e.mean()) if e.mean() != 0 else math.inf,
        offset_a=float(coef[0]),
        slope=float(coef[1]),
        r_squared=1.0 - float(resid @ resid) / sst if sst > 0 else math.nan,
    )


@dataclass(frozen=True)
class VoltageRole:
    """What the ESC voltage field is: the motor terminal voltage e (fit e = R i + kE v) or
    the supply the ESC runs from (the pack: no information on R and kappa_E)."""

    kind: Literal["none", "supply", "terminal"]
    detail: str


def esc_voltage_role(flights: list[FlightData]) -> VoltageRole:
    volts, speeds, packs = [], [], []
    for f in flights:
        r = f.rotors
        ok = np.isfinite(r.voltages_v) & (r.voltages_v > 0) & (r.speeds_rad_s > 0)
        volts.append(r.voltages_v[ok])
        speeds.append(r.speeds_rad_s[ok])
        if f.battery is not None and f.battery.has_voltage:
            packs.append(f.battery.voltage_v[np.isfinite(f.battery.voltage_v)])
    v = np.concatenate(volts) if volts else np.zeros(0)
    if len(v) < 3:
        return VoltageRole("none", "the ESCs report no voltage")
    w = np.concatenate(speeds)
    spread = float(np.std(v) / np.mean(v))
    speed_spread = float(np.std(w) / np.mean(w))
    pack = float(np.median(np.concatenate(packs))) if packs else math.nan
    med = float(np.median(v))
    near_pack = math.isfinite(pack) and abs(med - pack) <= 0.1 * pack
    if near_pack or spread < 0.3 * speed_spread:
        where = f", the pack reads {pack:.2f} V" if math.isfinite(pack) else ""
        return VoltageRole(
            "supply",
            f"the ESC voltage is the supply voltage, not the motor terminal voltage (median "
            f"{med:.2f} V{where}; spread {100 * spread:.1f}% against {100 * speed_spread:.1f}% "
            "for the rotor speed)",
        )
    return VoltageRole(
        "terminal",
        f"the ESC voltage follows the rotor speed (median {med:.2f} V, spread {100 * spread:.1f}%):"
        " taken as the motor terminal voltage e",
    )
