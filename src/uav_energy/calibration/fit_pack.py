"""What a log says about the pack: internal resistance, capacity, and whether KiBaM can be
identified at all.

- Internal resistance from the voltage sag: V = V_oc - R_int I, with V_oc allowed to drift
  slowly, so the regression is done within short windows (each window's means removed:
  V - <V>_w = -R_int (I - <I>_w)). The battery current is the pack's own measurement.
- Capacity from consumed charge against the state of charge the vehicle reports:
  consumed = c - B x remaining (PX4 and ArduPilot compute remaining = 1 - consumed/B when
  their capacity parameter is set). Needs a change of at least 5 points of the remaining
  fraction (it is reported in whole percent: a smaller change leaves the slope to the
  rounding); PX4 without a capacity parameter estimates remaining from voltage, which
  rarely gives a usable slope. (The simulator reports the available well's fill
  y1/(omega B), so there the slope is omega B.)
- KiBaM omega and k_F shape *when* the available well runs dry; a log that uses a small
  part of the pack cannot identify them, and this calibrator does not fit them: it says how
  much of the pack the log used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from uav_energy.calibration.dataset import BatterySeries, FlightData
from uav_energy.calibration.lsq import Estimate, LinearFit, ParamSpec, fit_linear
from uav_energy.model.params import BatteryParams

WINDOW_S = 10.0
CELL_NOMINAL_V = 3.7
CELL_MID_V = 3.8
"""A LiPo cell under load spends most of a flight near 3.8 V (4.2 V full, ~3.3 V empty)."""
MIN_SOC_CHANGE = 0.10
KIBAM_MIN_USE = 0.8


@dataclass(frozen=True)
class PackCalibration:
    internal_resistance: LinearFit | None
    internal_resistance_note: str
    capacity: LinearFit | None
    capacity_note: str
    used_charge_as: float
    used_fraction: float | None
    """Of the capacity the result uses (fitted, the log's parameter, or the base)."""
    capacity_source: str
    kibam_note: str
    battery: BatteryParams
    nominal_voltage_note: str = ""

    def estimate(self, which: str) -> Estimate | None:
        fit = self.internal_resistance if which == "internal_resistance_ohm" else self.capacity
        return None if fit is None else fit.estimates[0]


def _series(flights: list[FlightData]) -> list[BatterySeries]:
    return [f.battery for f in flights if f.battery is not None]


def fit_internal_resistance(
    series: list[BatterySeries], base: BatteryParams, window_s: float = WINDOW_S
) -> tuple[LinearFit | None, str]:
    dv, di = [], []
    for b in series:
        ok = np.isfinite(b.voltage_v) & np.isfinite(b.current_a)
        t, v, i = b.time_s[ok], b.voltage_v[ok], b.current_a[ok]
        if len(t) < 3:
            continue
        win = np.floor((t - t[0]) / window_s).astype(int)
        for w in np.unique(win):
            m = win == w
            if np.count_nonzero(m) < 3:
                continue
            dv.append(v[m] - v[m].mean())
            di.append(i[m] - i[m].mean())
    if not dv:
        return None, "not identifiable: the log has no battery voltage and current together"
    x, y = np.concatenate(di), np.concatenate(dv)
    if len(y) < 10 or float(np.std(x)) < 0.5:
        return None, (
            f"not identifiable: the battery current barely varies within {window_s:g} s windows "
            f"({len(y)} samples, spread {float(np.std(x)):.2f} A)"
        )
    spec = ParamSpec(
        "internal_resistance_ohm", "R_int", "ohm", base.internal_resistance_ohm, lower=0.0
    )
    fit = fit_linear(-x[:, None], y, (spec,))
    e = fit.estimates[0]
    if not e.identified:
        return fit, f"not identifiable: {e.reason}"
    return fit, (
        f"from the voltage sag within {window_s:g} s windows ({len(y)} samples, "
        f"R^2 {fit.r_squared:.2f})"
    )


def fit_capacity(flights: list[FlightData], base: BatteryParams) -> tuple[LinearFit | None, str]:
    xs, ys, changes = [], [], []
    wells = [f.simulated for f in flights if f.battery is not None]
    for f in flights:
        b = f.battery
        if b is None:
            continue
        ok = np.isfinite(b.consumed_as) & np.isfinite(b.remaining_fraction)
        if np.count_nonzero(ok) < 3:
            continue
        q, soc = b.consumed_as[ok], b.remaining_fraction[ok]
        changes.append(float(soc.max() - soc.min()))
        # consumed = c - B x remaining; the simulator's remaining is y1/(omega B)
        per_unit = base.splitting_factor if f.simulated else 1.0
        xs.append(-(soc - soc.mean()) * per_unit)
        ys.append(q - q.mean())
    if not xs:
        return None, "not identifiable: the log lacks consumed charge or state of charge"
    change = max(changes)
    if change < MIN_SOC_CHANGE - 1e-9:
        return None, (
            f"not identifiable: the reported state of charge changes by {100 * change:.1f} "
            f"points (needs >= {100 * MIN_SOC_CHANGE:.0f})"
        )
    spec = ParamSpec("capacity_as", "B", "As", base.capacity_as, lower=0.0)
    fit = fit_linear(np.concatenate(xs)[:, None], np.concatenate(ys), (spec,))
    e = fit.estimates[0]
    if not e.identified:
        return fit, f"not identifiable: {e.reason}"
    how = (
        f" (a simulator log: remaining = y1/(omega B) with omega {base.splitting_factor:g})"
        if all(wells)
        else ""
    )
    return fit, (
        f"from consumed charge against the reported state of charge ({100 * change:.0f} points, "
        f"R^2 {fit.r_squared:.3f}){how}"
    )


def nominal_voltage(series: list[BatterySeries], base: BatteryParams) -> tuple[float, str]:
    """e_nom = cells x 3.7 V, with the cell count whose cell voltage at the log's median
    pack voltage is nearest 3.8 V (a loaded LiPo mid-flight)."""
    volts = [b.voltage_v[np.isfinite(b.voltage_v)] for b in series]
    v = np.concatenate(volts) if volts else np.zeros(0)
    if len(v) == 0:
        return base.nominal_voltage_v, (
            f"nominal voltage: kept at {base.nominal_voltage_v:g} V (the log has no pack voltage)"
        )
    med = float(np.median(v))
    cells = max(1, min(range(1, 25), key=lambda n: abs(med / n - CELL_MID_V)))
    e_nom = cells * CELL_NOMINAL_V
    return e_nom, (
        f"nominal voltage {e_nom:.1f} V: {cells} cells ({med:.2f} V median pack voltage, "
        f"{med / cells:.2f} V per cell)"
    )


def _used_charge_as(series: list[BatterySeries]) -> float:
    total = 0.0
    for b in series:
        q = b.consumed_as[np.isfinite(b.consumed_as)]
        if len(q) >= 2:
            total += float(q[-1] - q[0])
            continue
        ok = np.isfinite(b.current_a)
        if np.count_nonzero(ok) >= 2:
            total += float(np.trapezoid(b.current_a[ok], b.time_s[ok]))
    return total


def calibrate_pack(flights: list[FlightData], base: BatteryParams) -> PackCalibration:
    from dataclasses import replace

    series = _series(flights)
    r_fit, r_note = fit_internal_resistance(series, base)
    c_fit, c_note = fit_capacity(flights, base)
    changes: dict[str, Any] = {}  # BatteryParams' scalars (its OCV curve is a tuple)
    if r_fit is not None and r_fit.estimates[0].identified:
        changes["internal_resistance_ohm"] = r_fit.estimates[0].value
    params = [f.capacity_param_as for f in flights if f.capacity_param_as]
    if c_fit is not None and c_fit.estimates[0].identified:
        changes["capacity_as"] = c_fit.estimates[0].value
        source = "fitted"
    elif params:
        changes["capacity_as"] = float(params[0])
        source = f"the log's capacity parameter ({flights[0].capacity_note})"
    else:
        notes = "; ".join(sorted({f.capacity_note for f in flights}))
        source = f"the base profile ({notes})"
    e_nom, e_note = nominal_voltage(series, base)
    changes["nominal_voltage_v"] = e_nom
    battery = replace(base, **changes)
    used = _used_charge_as(series)
    fraction = used / battery.capacity_as if battery.capacity_as > 0 else None
    if fraction is None or not math.isfinite(fraction):
        kibam = "KiBaM omega and k_F: not identifiable: the log has no consumed charge"
    elif fraction < KIBAM_MIN_USE:
        kibam = (
            f"KiBaM omega and k_F: not identifiable: the log uses {100 * fraction:.1f}% of the "
            f"pack ({used:.0f} of {battery.capacity_as:.0f} As, capacity from {source}); they "
            f"shape when the available well runs dry and need a discharge to near empty "
            f"(>= {100 * KIBAM_MIN_USE:.0f}%); kept at omega {base.splitting_factor:g}, "
            f"k_F {base.rate_constant_per_s:.3g} /s"
        )
    else:
        kibam = (
            f"KiBaM omega and k_F: not fitted (the log uses {100 * fraction:.0f}% of the pack, "
            "but this calibrator does not fit KiBaM); kept at the base values"
        )
    return PackCalibration(
        internal_resistance=r_fit,
        internal_resistance_note=r_note,
        capacity=c_fit,
        capacity_note=c_note,
        used_charge_as=used,
        used_fraction=fraction,
        capacity_source=source,
        kibam_note=kibam,
        battery=battery,
        nominal_voltage_note=e_note,
    )
