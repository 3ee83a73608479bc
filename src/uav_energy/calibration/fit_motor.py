"""Fit the motor model (paper eqs. current and DCmotor) to a log's rotor speeds.

Current, per rotor (eq. current)::

    i = (T_f + kappa_0 v^2 + D_f v + J dv/dt) / kappa_T

is linear in T_f/kT, D_f/kT, kappa_0/kT and J/kT: the design columns are 1, v, v^2, dv/dt.
From current alone only these ratios are identifiable, so kappa_T stays at the base
profile's value (from its kV) and the physical constants are the ratios times kappa_T.

- ``--truth esc``: every ESC sample of a driven rotor is a point (the ESC current is the
  model's i_r, as the simulator and the paper define it). Samples with a current <= 0 (a
  rotor not driven, or regenerating: eq. current holds for a driven rotor) and their
  neighbours (the command switched in between) are left out and counted.
- ``--truth battery`` (the default where the log has a battery current): the paper's
  accounting plus the avionics current, i_bat = sum_r i_r + I_av (``[avionics] current_a``,
  what the rest of the vehicle draws), at the battery's sample times, with rotor speeds and
  dv/dt interpolated there; the design columns are sums over the spinning rotors. I_av is
  collinear with T_f/kT while the same rotors spin throughout, so the split needs more than
  the battery current: where the log has ESC currents, I_av is the gap between the battery
  current and the ESC sum (a one-parameter bounded fit, >= 0, with its standard error) and
  the motor terms are fitted to i_bat - I_av; without ESC currents, I_av is a fifth column,
  and when the number of spinning rotors never changes T_f/kT is kept at the base (I_av is
  then the gap to what the motors draw). We use the paper's accounting rather than the
  power balance because it is what the monitor computes by default, it is linear in the
  identifiable ratios, and it needs no R and kappa_E, which current alone cannot give.

R and kappa_E (eq. DCmotor) need a voltage: :mod:`~uav_energy.calibration.fit_electrical`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import SupportsInt

import numpy as np
from numpy.typing import NDArray

from uav_energy.calibration.checks import Truth
from uav_energy.calibration.dataset import FlightData, smoothed_derivative
from uav_energy.calibration.fit_electrical import ElectricalFit, fit_electrical, interp_finite
from uav_energy.calibration.lsq import Estimate, LinearFit, ParamSpec, fit_linear
from uav_energy.model.params import MotorParams

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

MOTOR_FIELDS = (
    "friction_torque_n_m",
    "viscous_damping_n_m_s_rad",
    "drag_coefficient_n_m_s2_rad2",
    "rotor_inertia_kg_m2",
)


@dataclass(frozen=True)
class CurrentPoints:
    """The samples of the current fit, one per (time, rotor) for ESC truth, one per battery
    sample for battery truth."""

    truth: Truth
    time_s: FloatArray
    flight_index: IntArray
    rotor_index: IntArray
    """Rotor 0-3, or -1 for a battery sample (sums over rotors)."""
    design: FloatArray
    """(m, 4): 1, v, v^2, dv/dt (ESC) or their sums over the spinning rotors (battery)."""
    current_a: FloatArray
    speed_rad_s: FloatArray
    """The rotor's speed (ESC) or the mean speed of the spinning rotors (battery)."""
    supply_v: FloatArray
    """Voltage that turns a current into a power for the figures (NaN: unknown)."""
    esc_sum_a: FloatArray
    """Battery truth: the ESC currents summed at the battery sample (NaN: the log has none);
    ESC truth: NaN."""
    left_out: tuple[tuple[str, int], ...]

    def __len__(self) -> int:
        return len(self.current_a)


def _supply(f: FlightData, t: FloatArray) -> FloatArray:
    b = f.battery
    if b is None or not b.has_voltage:
        return np.full(len(t), np.nan)
    return interp_finite(t, b.time_s, b.voltage_v)


def _esc_sum(f: FlightData, t: FloatArray) -> FloatArray:
    """The four ESC currents summed, at times ``t`` (NaN where the log has no ESC current;
    a rotor with no reading counts as 0, as in the monitor's accounting)."""
    r = f.rotors
    if not r.has_current:
        return np.full(len(t), np.nan)
    known = np.any(np.isfinite(r.currents_a), axis=1)
    total = np.nansum(np.where(np.isfinite(r.currents_a), r.currents_a, 0.0), axis=1)
    return interp_finite(t, r.time_s[known], total[known])


def current_points(
    flights: list[FlightData], truth: Truth, half_window_s: float | None = None
) -> CurrentPoints:
    cols: dict[str, list[FloatArray]] = {k: [] for k in ("t", "f", "r", "x", "i", "v", "u", "e")}
    left: dict[str, int] = {}

    def drop(reason: str, n: SupportsInt) -> None:
        if n:
            left[reason] = left.get(reason, 0) + int(n)

    for fi, f in enumerate(flights):
        r = f.rotors
        accel = smoothed_derivative(r.time_s, r.speeds_rad_s, half_window_s)
        if truth == "esc":
            v, i, a = r.speeds_rad_s, r.currents_a, accel
            driven = np.isfinite(i) & (i > 0)
            neighbour = np.zeros_like(driven)
            neighbour[1:] |= ~driven[:-1]
            neighbour[:-1] |= ~driven[1:]
            spinning = np.isfinite(v) & (v > 0)
            drop("rotor stopped or speed unknown", np.count_nonzero(~spinning & np.isfinite(i)))
            drop(
                "current <= 0 or unknown (rotor not driven, or regenerating)",
                np.count_nonzero(spinning & ~driven),
            )
            near = spinning & driven & neighbour
            drop(
                "next to a sample of a rotor not driven (its dv/dt spans the switch)",
                np.count_nonzero(near),
            )
            no_a = spinning & driven & ~neighbour & ~np.isfinite(a)
            drop("dv/dt unknown (too few samples around)", np.count_nonzero(no_a))
            ok = spinning & driven & ~neighbour & np.isfinite(a)
            rows, rotors = np.nonzero(ok)
            vv, aa = v[rows, rotors], a[rows, rotors]
            volts = r.voltages_v[rows, rotors]
            supply = np.where(np.isfinite(volts) & (volts > 0), volts, _supply(f, r.time_s[rows]))
            cols["t"].append(r.time_s[rows])
            cols["r"].append(rotors.astype(float))
            cols["x"].append(np.column_stack([np.ones_like(vv), vv, vv * vv, aa]))
            cols["i"].append(i[rows, rotors])
            cols["v"].append(vv)
            cols["u"].append(supply)
            cols["e"].append(np.full(len(rows), np.nan))
        else:
            b = f.battery
            assert b is not None
            t0, t1 = f.rotor_span_s
            inside = (b.time_s >= t0) & (b.time_s <= t1)
            drop("battery sample outside the rotor data", np.count_nonzero(~inside))
            known = inside & np.isfinite(b.current_a)
            drop("battery current unknown", np.count_nonzero(inside & ~known))
            t = b.time_s[known]
            v = np.column_stack(
                [interp_finite(t, r.time_s, r.speeds_rad_s[:, k]) for k in range(4)]
            )
            a = np.column_stack([interp_finite(t, r.time_s, accel[:, k]) for k in range(4)])
            spin = np.isfinite(v) & (v > 0) & np.isfinite(a)
            vs = np.where(spin, v, 0.0)
            as_ = np.where(spin, a, 0.0)
            n = spin.sum(axis=1).astype(float)
            ok = n > 0
            drop("no rotor spinning", np.count_nonzero(~ok))
            x = np.column_stack([n, vs.sum(1), (vs * vs).sum(1), as_.sum(1)])[ok]
            cols["t"].append(t[ok])
            cols["r"].append(np.full(np.count_nonzero(ok), -1.0))
            cols["x"].append(x)
            cols["i"].append(b.current_a[known][ok])
            cols["v"].append(vs.sum(1)[ok] / n[ok])
            cols["u"].append(_supply(f, t[ok]))
            cols["e"].append(_esc_sum(f, t[ok]))
        cols["f"].append(np.full(len(cols["t"][-1]), float(fi)))

    def cat(k: str, width: int = 0) -> FloatArray:
        if not cols[k]:
            return np.zeros((0, width)) if width else np.zeros(0)
        return np.concatenate(cols[k])

    return CurrentPoints(
        truth=truth,
        time_s=cat("t"),
        flight_index=cat("f").astype(np.int64),
        rotor_index=cat("r").astype(np.int64),
        design=cat("x", 4).reshape(-1, 4),
        current_a=cat("i"),
        speed_rad_s=cat("v"),
        supply_v=cat("u"),
        esc_sum_a=cat("e"),
        left_out=tuple(sorted(left.items())),
    )


def current_specs(motor: MotorParams) -> tuple[ParamSpec, ...]:
    kT = motor.torque_constant_n_m_a
    return (
        ParamSpec("friction_torque_n_m", "T_f/kappa_T", "A", motor.friction_torque_n_m / kT),
        ParamSpec(
            "viscous_damping_n_m_s_rad",
            "D_f/kappa_T",
            "A.s/rad",
            motor.viscous_damping_n_m_s_rad / kT,
        ),
        ParamSpec(
            "drag_coefficient_n_m_s2_rad2",
            "kappa_0/kappa_T",
            "A.s^2/rad^2",
            motor.drag_coefficient_n_m_s2_rad2 / kT,
        ),
        ParamSpec("rotor_inertia_kg_m2", "J/kappa_T", "A.s^2/rad", motor.rotor_inertia_kg_m2 / kT),
    )


MIN_GAP_SAMPLES = 10
"""Battery samples with a known ESC sum needed to take the avionics current from the gap."""


@dataclass(frozen=True)
class LoadOffset:
    """The avionics current I_av in i_bat = sum_r i_r + I_av (``[avionics] current_a``)."""

    estimate: Estimate | None
    """None when it is not fitted (ESC truth: the motors alone)."""
    source: str
    """"gap to the ESC sum", "battery fit" or "none"."""
    note: str

    @property
    def identified(self) -> bool:
        return self.estimate is not None and self.estimate.identified


def offset_spec(base_offset_a: float) -> ParamSpec:
    return ParamSpec("current_a", "I_avionics", "A", base_offset_a)


def fit_current(
    points: CurrentPoints, motor: MotorParams, base_offset_a: float = 0.0
) -> tuple[LinearFit, LoadOffset]:
    """Eq. current fitted to the points (the estimates are the ratios x/kappa_T) and, for
    battery truth, the avionics current (see the module docstring). The returned fit's
    ``target`` is the measured current and ``fitted`` the model's, offset included."""
    specs = current_specs(motor)
    if points.truth == "esc":
        none = LoadOffset(None, "none", "not fitted with --truth esc (the motors alone)")
        return fit_linear(points.design, points.current_a, specs), none
    gap_known = np.isfinite(points.esc_sum_a)
    if np.count_nonzero(gap_known) >= MIN_GAP_SAMPLES:
        gap = (points.current_a - points.esc_sum_a)[gap_known]
        g = fit_linear(np.ones((len(gap), 1)), gap, (offset_spec(base_offset_a),))
        est = g.estimates[0]
        mean_gap = float(np.mean(gap))
        note = (
            f"the gap between the battery current and the ESC sum (mean {mean_gap:.2f} A over "
            f"{len(gap)} battery samples, {g.outliers} left out as outliers)"
        )
        if not est.identified:
            note += f"; not identifiable ({est.reason}): kept at {est.value:.4g} A (base)"
        target = points.current_a - est.value
        fit = fit_linear(points.design, target, specs)
        fit = replace(fit, target=points.current_a, fitted=fit.fitted + est.value)
        return fit, LoadOffset(est, "gap to the ESC sum", note)
    x = np.column_stack([points.design, np.ones(len(points))])
    n = points.design[:, 0]
    fixed = None
    note = "a fifth column of the battery fit (the log has no ESC current)"
    if len(n) and float(np.ptp(n)) == 0.0:
        fixed = {
            "friction_torque_n_m": "collinear with the avionics current while the same rotors "
            "spin throughout (no ESC current to split them)"
        }
        note += (
            "; T_f/kappa_T is collinear with it (the same rotors spin throughout) and stays "
            "the base's, so the avionics current is the gap to what the motors draw"
        )
    full = fit_linear(x, points.current_a, (*specs, offset_spec(base_offset_a)), fixed=fixed)
    est = full.estimates[-1]
    if not est.identified:
        note += f"; not identifiable ({est.reason}): kept at {est.value:.4g} A (base)"
    fit = replace(full, estimates=full.estimates[:-1])
    return fit, LoadOffset(est, "battery fit", note)


@dataclass(frozen=True)
class MotorCalibration:
    truth: Truth
    points: CurrentPoints
    current: LinearFit
    offset: LoadOffset
    electrical: ElectricalFit
    base: MotorParams
    motor: MotorParams
    """The base with every identified field replaced."""

    @property
    def torque_constant_n_m_a(self) -> float:
        return self.base.torque_constant_n_m_a

    def physical(self, name: str) -> tuple[float, float | None, bool]:
        """(value, std, identified) of a MotorParams field."""
        if name in MOTOR_FIELDS:
            e = self.current.by_name(name)
            kT = self.torque_constant_n_m_a
            return e.value * kT, None if e.std is None else e.std * kT, e.identified
        if self.electrical.fit is not None and name in (
            "resistance_ohm",
            "back_emf_constant_v_s_rad",
        ):
            e = self.electrical.fit.by_name(name)
            return e.value, e.std, e.identified
        return float(getattr(self.motor, name)), None, False


def calibrate_motor(
    flights: list[FlightData],
    base: MotorParams,
    truth: Truth,
    half_window_s: float | None = None,
    base_offset_a: float = 0.0,
) -> MotorCalibration:
    points = current_points(flights, truth, half_window_s)
    current, offset = fit_current(points, base, base_offset_a)
    electrical = fit_electrical(flights, base)
    kT = base.torque_constant_n_m_a
    changes: dict[str, float] = {}
    for e in current.estimates:
        if e.identified:
            changes[e.name] = e.value * kT
    if electrical.fit is not None:
        for name in ("resistance_ohm", "back_emf_constant_v_s_rad"):
            e = electrical.fit.by_name(name)
            if e.identified:
                changes[name] = e.value
    motor = replace(base, **changes)
    return MotorCalibration(truth, points, current, offset, electrical, base, motor)


def steady_current_curve_a(cal: MotorCalibration, speeds_rad_s: FloatArray) -> FloatArray:
    """One rotor's fitted current at constant speed (dv/dt = 0)."""
    th = [e.value for e in cal.current.estimates]
    v = np.asarray(speeds_rad_s, dtype=float)
    return th[0] + th[1] * v + th[2] * v * v


def describe_torque_constant(cal: MotorCalibration) -> str:
    kT = cal.torque_constant_n_m_a
    kv = 60.0 / (2.0 * math.pi * kT)
    return (
        f"kappa_T kept at the base profile's {kT:.6g} N.m/A (kV {kv:.0f} rpm/V): current alone "
        "identifies only the ratios x/kappa_T, so the physical constants are ratio x kappa_T "
        "(give the motor's kV in the base profile, kv_rpm_per_v, to scale them)"
    )
