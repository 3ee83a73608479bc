"""R and kappa_E of the motor model (paper eq. DCmotor, e = R i + kappa_E v).

They need a voltage: the ESC voltage when it is the motor terminal voltage (it follows the
rotor speed and is not the pack's), else the power balance V_pack i_bat = sum_r e_r i_r +
P_U = R sum i_r^2 + kappa_E sum v_r i_r + P_U with the ESC currents, when the log's battery
current closes it (R^2 >= 0.99) and is not simply the ESC sum plus a constant (the paper's
accounting, slope 1 within 5%: then it carries no information on R and kappa_E). Otherwise
they are not identifiable and the report says why.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from uav_energy.calibration.checks import esc_voltage_role
from uav_energy.calibration.dataset import FlightData
from uav_energy.calibration.lsq import LinearFit, ParamSpec, fit_linear
from uav_energy.model.params import MotorParams

FloatArray = NDArray[np.float64]

POWER_BALANCE_MIN_R2 = 0.99
PAPER_ACCOUNTING_SLOPE = 0.05
"""i_bat = c + b sum i_esc with |b - 1| <= 5%: the battery current is the ESC sum plus a
constant load, additive: no information on R and kappa_E (the paper's accounting)."""


def interp_finite(t: FloatArray, ts: FloatArray, ys: FloatArray) -> FloatArray:
    """Linear interpolation of the finite samples of (ts, ys) at t (NaN with < 2)."""
    ok = np.isfinite(ys)
    if np.count_nonzero(ok) < 2:
        return np.full(len(t), np.nan)
    return np.interp(t, ts[ok], ys[ok])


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
            [np.clip(interp_finite(t, r.time_s, r.currents_a[:, k]), 0, None) for k in range(4)]
        )
        v = np.column_stack([interp_finite(t, r.time_s, r.speeds_rad_s[:, k]) for k in range(4)])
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
