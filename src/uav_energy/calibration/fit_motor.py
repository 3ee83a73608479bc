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
- ``--truth battery``: the paper's accounting i_bat = sum_r i_r + P_U/e_tr at the battery's
  sample times, with rotor speeds and dv/dt interpolated there; the design columns are sums
  over the spinning rotors. A constant load (P_U/e_tr, avionics) is collinear with T_f/kT
  while the same rotors spin throughout, and the profile has no field for it, so T_f/kT
  absorbs it (the report says so). We use the paper's accounting rather than the power
  balance here because it is what the monitor computes by default, it is linear in the
  identifiable ratios, and it needs no R and kappa_E, which current alone cannot give.

R and kappa_E (eq. DCmotor, e = R i + kappa_E v) need a voltage: the ESC voltage when it
is the motor terminal voltage, else the power balance V_pack i_bat = sum_r e_r i_r + P_U =
R sum i_r^2 + kappa_E sum v_r i_r + P_U with the ESC currents, when the log's battery
current closes it (R^2 >= 0.99) and is not simply the ESC sum plus a constant (the paper's
accounting, slope 1 within 5%: then it carries no information on R and kappa_E).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import SupportsInt

import numpy as np
from numpy.typing import NDArray

from uav_energy.calibration.checks import Truth, esc_voltage_role
from uav_energy.calibration.dataset import FlightData, smoothed_derivative
from uav_energy.calibration.lsq import LinearFit, ParamSpec, fit_linear
from uav_energy.model.params import MotorParams

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

POWER_BALANCE_MIN_R2 = 0.99
PAPER_ACCOUNTING_SLOPE = 0.05
"""i_bat = c + b sum i_esc with |b - 1| <= 5%: the battery current is the ESC sum plus a
constant load, additive: no information on R and kappa_E (the paper's accounting)."""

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
    left_out: tuple[tuple[str, int], ...]

    def __len__(self) -> int:
        return len(self.current_a)


def _interp_finite(t: FloatArray, ts: FloatArray, ys: FloatArray) -> FloatArray:
    ok = np.isfinite(ys)
    if np.count_nonzero(ok) < 2:
        return np.full(len(t), np.nan)
    return np.interp(t, ts[ok], ys[ok])


def _supply(f: FlightData, t: FloatArray) -> FloatArray:
    b = f.battery
    if b is None or not b.has_voltage:
        return np.full(len(t), np.nan)
    return _interp_finite(t, b.time_s, b.voltage_v)


def current_points(
    flights: list[FlightData], truth: Truth, half_window_s: float | None = None
) -> CurrentPoints:
    cols: dict[str, list[FloatArray]] = {k: [] for k in ("t", "f", "r", "x", "i", "v", "u")}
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
                [_interp_finite(t, r.time_s, r.speeds_rad_s[:, k]) for k in range(4)]
            )
            a = np.column_stack([_interp_finite(t, r.time_s, accel[:, k]) for k in range(4)])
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


def fit_current(points: CurrentPoints, motor: MotorParams) -> LinearFit:
    """Eq. current fitted to the points; the estimates are the ratios x/kappa_T."""
    return fit_linear(points.design, points.current_a, current_specs(motor))


@dataclass(frozen=True)
class ElectricalFit:
    """R and kappa_E: from the terminal voltage, the power balance, or not at all."""

    source: str
    """"terminal voltage", "power balance" or "none"."""
    note: str
    fit: LinearFit | None

    def identified(self, name: str) -> bool:
        if self.fit is None:
            return False
        return self.fit.by_name(name).identified


def _electrical_specs(motor: MotorParams) -> tuple[ParamSpec, ParamSpec]:
    return (
        ParamSpec("resistance_ohm", "R", "ohm", motor.resistance_ohm),
        ParamSpec(
            "back_emf_constant_v_s_rad", "kappa_E", "V.s/rad", motor.back_emf_constant_v_s_rad
        ),
    )


def fit_electrical(flights: list[FlightData], motor: MotorParams) -> ElectricalFit:
    role = esc_voltage_role(flights)
    if role.kind == "terminal":
        return _terminal_voltage_fit(flights, motor, role.detail)
    why = role.detail
    pb = _power_balance_fit(flights, motor)
    if isinstance(pb, str):
        return ElectricalFit("none", f"{why}; {pb}", None)
    if not pb.r_squared >= POWER_BALANCE_MIN_R2:
        return ElectricalFit(
            "none",
            f"{why}; the power balance V_pack i_bat = R sum i^2 + kappa_E sum v i + P_U does "
            f"not close (R^2 {pb.r_squared:.3f} < {POWER_BALANCE_MIN_R2})",
            None,
        )
    return ElectricalFit(
        "power balance",
        f"{why}; R and kappa_E from the power balance V_pack i_bat = R sum i_r^2 + kappa_E "
        f"sum v_r i_r + P_U with the ESC currents (R^2 {pb.r_squared:.4f})",
        pb,
    )


def _terminal_voltage_fit(
    flights: list[FlightData], motor: MotorParams, detail: str
) -> ElectricalFit:
    xs, ys = [], []
    for f in flights:
        r = f.rotors
        ok = (
            np.isfinite(r.voltages_v)
            & np.isfinite(r.currents_a)
            & (r.currents_a > 0)
            & (r.speeds_rad_s > 0)
        )
        xs.append(np.column_stack([r.currents_a[ok], r.speeds_rad_s[ok]]))
        ys.append(r.voltages_v[ok])
    x, y = np.concatenate(xs), np.concatenate(ys)
    return ElectricalFit("terminal voltage", detail, fit_linear(x, y, _electrical_specs(motor)))


def _power_balance_fit(flights: list[FlightData], motor: MotorParams) -> LinearFit | str:
    xs: list[FloatArray] = []
    ys: list[FloatArray] = []
    gaps: list[FloatArray] = []
    bats: list[FloatArray] = []
    for f in flights:
        b, r = f.battery, f.rotors
        if b is None or not (b.has_current and b.has_voltage) or not r.has_current:
            return "the log lacks ESC currents or battery voltage and current for a power balance"
        t0, t1 = f.rotor_span_s
        m = (
            np.isfinite(b.current_a)
            & np.isfinite(b.voltage_v)
            & (b.time_s >= t0)
            & (b.time_s <= t1)
        )
        t = b.time_s[m]
        i = np.column_stack(
            [np.clip(_interp_finite(t, r.time_s, r.currents_a[:, k]), 0, None) for k in range(4)]
        )
        v = np.column_stack([_interp_finite(t, r.time_s, r.speeds_rad_s[:, k]) for k in range(4)])
        i, v = np.nan_to_num(i), np.nan_to_num(v)
        xs.append(np.column_stack([(i * i).sum(1), (v * i).sum(1), np.ones(len(t))]))
        ys.append(b.voltage_v[m] * b.current_a[m])
        gaps.append(b.current_a[m] - i.sum(1))
        bats.append(b.current_a[m])
    x, y = np.concatenate(xs), np.concatenate(ys)
    if len(y) < 10:
        return f"only {len(y)} battery samples for a power balance"
    esc_sum = np.concatenate(bats) - np.concatenate(gaps)
    bat = np.concatenate(bats)
    slope, offset = np.polyfit(esc_sum, bat, 1)
    if abs(slope - 1.0) <= PAPER_ACCOUNTING_SLOPE:
        return (
            f"the battery current follows the ESC sum plus a constant (battery = {offset:.2f} A "
            f"+ {slope:.3f} x ESC sum: the paper's accounting), so it carries no information on "
            "R and kappa_E"
        )
    specs = (*_electrical_specs(motor), ParamSpec("aux_power_w", "P_U", "W", 0.0))
    return fit_linear(x, y, specs)


@dataclass(frozen=True)
class MotorCalibration:
    truth: Truth
    points: CurrentPoints
    current: LinearFit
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
) -> MotorCalibration:
    points = current_points(flights, truth, half_window_s)
    current = fit_current(points, base)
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
    return MotorCalibration(truth, points, current, electrical, base, motor)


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
