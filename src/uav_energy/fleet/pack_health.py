"""One flight's pack health: its internal resistance and its usable capacity, with their
uncertainty, where the log identifies them (None and the reason where it does not).

Internal resistance R_int, from the voltage sag (:mod:`uav_energy.model.voltage`: terminal
voltage = OCV - I R_int). Within short windows (``WINDOW_S``) the open-circuit voltage
moves only with the charge drawn, so each window's means are removed from the voltage V,
the current I and the charge drawn Q (the integral of I) and one regression is made over
all the windows: V - <V>_w = -R_int (I - <I>_w) - s (Q - <Q>_w), where s is the slope of
the OCV against the charge (V/As). This is the classic dV/dI of current steps with the
drift of the OCV taken out, rather than left in the residual (which biases R_int where the
current steps and the OCV slides together). Assumptions: one R_int over the flight (no
temperature or state-of-charge dependence, no RC relaxation: a real pack's polarisation
settles in seconds, so its R_int here is the resistance at the window's time scale), the
voltage and the current measured at the same instant, the OCV linear in the charge within
a window. Solved with :func:`uav_energy.calibration.lsq.fit_linear` (non-negative,
identified only >= 3 standard errors from zero; samples > 5 robust sigma off left out and
counted); its standard error is widened for the window means the regression removed.

Usable capacity, from the vehicle's remaining % against its own coulomb counter (as
:mod:`uav_energy.estimator.pack_fit` reads them): at each step of the whole-percent
remaining fraction the fill is the middle of the two values and the consumed charge the
middle of the two reports; over a drain fill = a - Q / C, so the slope of Q against the
fill is the charge C the vehicle counts from 100% to 0%. A recording of this project's
simulator reports the available well's fill y1 / (omega B), so there C = omega B and the
capacity is C / omega with the profile's omega (said so); a flight controller that
computes its % from its capacity parameter gives that parameter back, which is not the
pack's health: when the log states the parameter and the fit is within 1% of it, the
capacity is None and the note says why. Needs ``MIN_STEPS`` steps of the remaining %.

No prior, no profile value, is ever returned as a figure: what is not identified is None.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uav_energy.calibration.dataset import BatterySeries, FlightData, load_flight
from uav_energy.calibration.lsq import ParamSpec, fit_linear
from uav_energy.estimator.config import MonitorConfig
from uav_energy.model.params import BatteryParams

FloatArray = NDArray[np.float64]

WINDOW_S = 10.0
MIN_SAMPLES = 10
MIN_CURRENT_SPREAD_A = 0.5
"""The current must vary within the windows (its spread after the window means are
removed) by at least this much, or the sag cannot be told from the noise."""
MIN_STEPS = 5
"""Steps of the remaining % for a capacity (each is one point of the line)."""
MAX_STEP = 0.011
"""A change of one whole percent (or less): a step; larger ones are jumps (a swap, a
reset, a voltage-based estimate) and are not read as points of the line."""
PARAMETER_ECHO = 0.01
"""A fitted capacity within 1% of the log's capacity parameter is that parameter."""


@dataclass(frozen=True)
class PackHealth:
    """One flight's pack: figures None where the log does not identify them."""

    internal_resistance_ohm: float | None
    internal_resistance_std_ohm: float | None
    capacity_as: float | None
    capacity_std_as: float | None
    notes: tuple[str, ...]
    """How each figure was found, or why it is None: the internal resistance's first,
    the capacity's second."""
    ocv_slope_v_per_as: float | None = None
    """The drift of the open-circuit voltage per As drawn, fitted with R_int."""

    def as_dict(self) -> dict[str, Any]:
        return {
            "internal_resistance_ohm": self.internal_resistance_ohm,
            "internal_resistance_std_ohm": self.internal_resistance_std_ohm,
            "capacity_as": self.capacity_as,
            "capacity_std_as": self.capacity_std_as,
            "ocv_slope_v_per_as": self.ocv_slope_v_per_as,
            "notes": list(self.notes),
        }


def estimate_pack_health(mcap_path: str | Path, config: MonitorConfig) -> PackHealth:
    """The pack health of the flight in ``mcap_path`` (a log as
    :func:`uav_energy.pipeline.open_log` accepts it; the profile's omega from ``config``)."""
    flight = load_flight(mcap_path, pole_pairs=config.pole_pairs)
    return pack_health_of(flight, config.vehicle.battery)


def pack_health_of(flight: FlightData, battery: BatteryParams) -> PackHealth:
    """The pack health of an already loaded flight (see the module docstring)."""
    b = flight.battery
    if b is None:
        why = "not identifiable: the log has no battery report (BATTERY_STATUS, SYS_STATUS)"
        return PackHealth(None, None, None, None, (why, why))
    r, r_std, slope, r_note = internal_resistance(b)
    c, c_std, c_note = usable_capacity(flight, b, battery)
    return PackHealth(r, r_std, c, c_std, (r_note, c_note), slope)


def _integrated_charge_as(t: FloatArray, i: FloatArray) -> FloatArray:
    if len(t) < 2:
        return np.zeros(len(t))
    steps = 0.5 * (i[1:] + i[:-1]) * np.diff(t)
    return np.concatenate([[0.0], np.cumsum(steps)])


def _window_demeaned(win: NDArray[np.int64], *columns: FloatArray) -> list[FloatArray]:
    out = [c.astype(float).copy() for c in columns]
    for w in np.unique(win):
        m = win == w
        for c in out:
            c[m] -= c[m].mean()
    return out


def internal_resistance(
    b: BatterySeries, window_s: float = WINDOW_S
) -> tuple[float | None, float | None, float | None, str]:
    """(R_int, its standard error, the OCV slope in V/As, how) from one battery series."""
    ok = np.isfinite(b.voltage_v) & np.isfinite(b.current_a) & (b.voltage_v > 0)
    t, v, i = b.time_s[ok], b.voltage_v[ok], b.current_a[ok]
    if len(t) < MIN_SAMPLES:
        return (
            None,
            None,
            None,
            (
                f"not identifiable: {len(t)} reports with both the pack voltage and current "
                f"(needs >= {MIN_SAMPLES})"
            ),
        )
    q = _integrated_charge_as(t, i)
    win = np.floor((t - t[0]) / window_s).astype(np.int64)
    counts = np.bincount(win)
    keep = counts[win] >= 3
    t, v, i, q, win = t[keep], v[keep], i[keep], q[keep], win[keep]
    windows = len(np.unique(win))
    dv, di, dq = _window_demeaned(win, v, i, q)
    spread = float(np.std(di)) if len(di) else 0.0
    if len(dv) < MIN_SAMPLES or spread < MIN_CURRENT_SPREAD_A:
        return (
            None,
            None,
            None,
            (
                f"not identifiable: the battery current barely varies within {window_s:g} s "
                f"windows ({len(dv)} samples, spread {spread:.2f} A; needs >= "
                f"{MIN_CURRENT_SPREAD_A:g} A)"
            ),
        )
    specs = (
        ParamSpec("internal_resistance_ohm", "R_int", "ohm", 0.0, lower=0.0),
        ParamSpec("ocv_slope_v_per_as", "dOCV/dQ", "V/As", 0.0, lower=0.0),
    )
    fit = fit_linear(np.column_stack([-di, -dq]), dv, specs)
    e, s = fit.estimates
    if not e.identified or e.std is None:
        return None, None, None, f"not identifiable: {e.reason or 'the fit does not pin it'}"
    used = int(np.count_nonzero(fit.used))
    dof = used - len(specs)
    # the window means removed are parameters too: the residual variance has fewer dof
    if dof - windows <= 0:
        return (
            None,
            None,
            None,
            (
                f"not identifiable: {used} reports in {windows} windows leave no degree of "
                "freedom for the uncertainty"
            ),
        )
    std = e.std * math.sqrt(dof / (dof - windows))
    slope = s.value if s.identified else None
    left_out = len(dv) - used
    return (
        e.value,
        std,
        slope,
        (
            f"from the voltage sag against the current within {window_s:g} s windows, the "
            f"open-circuit drift with the charge drawn taken out ({used} reports in {windows} "
            f"window{'s' if windows != 1 else ''}"
            f"{f', {left_out} left out as outliers' if left_out else ''}, "
            f"R^2 {fit.r_squared:.3f})"
        ),
    )


def _steps(b: BatterySeries) -> tuple[FloatArray, FloatArray, int, int]:
    """(fill at each step of the remaining %, consumed charge there, jumps skipped, rises
    of the % while the counter did not fall)."""
    ok = np.isfinite(b.remaining_fraction) & np.isfinite(b.consumed_as)
    f, q = b.remaining_fraction[ok], b.consumed_as[ok]
    fills, charges, jumps, rises = [], [], 0, 0
    for j in range(1, len(f)):
        change = f[j] - f[j - 1]
        if change == 0.0:
            continue
        if change > 0 and q[j] >= q[j - 1]:
            rises += 1  # more left while nothing came in: not a count of charge
        if abs(change) > MAX_STEP or change > 0:
            jumps += 1  # not a step of a drain: a swap, a reset, a charge
            continue
        fills.append(0.5 * (f[j] + f[j - 1]))
        charges.append(0.5 * (q[j] + q[j - 1]))
    return np.array(fills), np.array(charges), jumps, rises


def usable_capacity(
    flight: FlightData, b: BatterySeries, battery: BatteryParams
) -> tuple[float | None, float | None, str]:
    """(capacity, its standard error, how) from the steps of the remaining %."""
    fills, charges, jumps, rises = _steps(b)
    if rises:
        return (
            None,
            None,
            (
                f"not identifiable: the remaining % rose {rises} times while the consumed charge "
                "did not fall: the vehicle estimates it from the voltage, it does not count it"
            ),
        )
    skipped = f"; {jumps} jumps of the remaining % not used" if jumps else ""
    if len(fills) < MIN_STEPS:
        return (
            None,
            None,
            (
                f"not identifiable: the remaining % steps {len(fills)} "
                f"time{'s' if len(fills) != 1 else ''} (needs >= "
                f"{MIN_STEPS}: a longer flight, or a vehicle that reports its remaining %)"
                f"{skipped}"
            ),
        )
    spec = ParamSpec("counted_capacity_as", "C", "As", 0.0, lower=0.0)
    x = -(fills - fills.mean())
    fit = fit_linear(x[:, None], charges - charges.mean(), (spec,))
    e = fit.estimates[0]
    if not e.identified or e.std is None:
        return None, None, f"not identifiable: {e.reason or 'the fit does not pin it'}"
    dof = int(np.count_nonzero(fit.used)) - 1
    if dof <= 1:
        return None, None, f"not identifiable: {dof + 1} steps leave no degree of freedom"
    counted, std = e.value, e.std * math.sqrt(dof / (dof - 1))  # the means removed
    how = (
        f"from {len(fills)} steps of the remaining % against the consumed charge "
        f"(R^2 {fit.r_squared:.4f}){skipped}"
    )
    param = flight.capacity_param_as
    if param and abs(counted - param) <= PARAMETER_ECHO * param:
        return (
            None,
            None,
            (
                f"not identifiable: the remaining % counts down the vehicle's capacity parameter "
                f"({flight.capacity_note}; fitted {counted:.0f} As): that is what it was told, "
                "not what the pack holds"
            ),
        )
    if flight.simulated:
        omega = battery.splitting_factor
        return (
            counted / omega,
            std / omega,
            (
                f"{how}; a simulator log: its % is the available well's fill y1/(omega B), so "
                f"B = {counted:.0f} As / omega {omega:g} (the profile's omega)"
            ),
        )
    return counted, std, f"{how}: the charge the vehicle counts from 100% to 0%"
