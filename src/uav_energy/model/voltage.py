"""Pack terminal voltage: not in the paper, needed to talk to ground stations.

KiBaM tracks charge, not voltage. For BATTERY_STATUS and the power-balance current mode
(:mod:`uav_energy.model.power_balance`) we use the simplest LiPo picture that keeps the empty point consistent with KiBaM: the
open-circuit cell voltage falls linearly with the *available* well's fill y1/(omega B),
from 4.2 V (full) to 3.3 V (y1 = 0, the pack is empty), and the terminal voltage sags by
I R_int (R_int = 0 by default: an ideal source, as the paper assumes).

A profile may give its own open-circuit curve (``[battery] ocv_cell_v`` at ``ocv_soc``, per
cell, validated in :mod:`uav_energy.model.params`): the cell voltage is then interpolated
linearly between its points at the same fill (held at its end points beyond them), and
read backwards by :func:`fill_from_open_circuit_v` (the monitor places a pack from its
resting voltage). Without one, the linear default above.
"""

from __future__ import annotations

from bisect import bisect_right

from uav_energy.model.kibam import KibamState
from uav_energy.model.params import BatteryParams

CELL_FULL_V = 4.2
CELL_EMPTY_V = 3.3
CELL_NOMINAL_V = 3.7


def cell_count(battery: BatteryParams) -> int:
    """Cells in series from the nominal voltage (3.7 V per LiPo cell): 11.1 V -> 3S."""
    return max(1, round(battery.nominal_voltage_v / CELL_NOMINAL_V))


def available_fraction(battery: BatteryParams, state: KibamState) -> float:
    """y1 / (omega B), clipped to [0, 1]: how full the available well is."""
    full = battery.splitting_factor * battery.capacity_as
    return min(max(state.available_charge_as / full, 0.0), 1.0)


def open_circuit_voltage_v(battery: BatteryParams, available_charge_as: float) -> float:
    """The open-circuit voltage at the available well's charge y1 (plain floats: the power
    balance evaluates it within every step): cells x (3.3 V + 0.9 V y1 / (omega B)), y1 /
    (omega B) clipped to [0, 1], so an empty pack stays at 3.3 V per cell; with the
    profile's OCV curve, cells x the curve at that fill instead."""
    full = battery.splitting_factor * battery.capacity_as
    f = min(max(available_charge_as / full, 0.0), 1.0)
    if battery.ocv_soc:
        return cell_count(battery) * _interpolate(battery.ocv_soc, battery.ocv_cell_v, f)
    return cell_count(battery) * (CELL_EMPTY_V + (CELL_FULL_V - CELL_EMPTY_V) * f)


def _interpolate(xs: tuple[float, ...], ys: tuple[float, ...], x: float) -> float:
    """Piecewise-linear ys(x), held at the end values beyond xs (xs strictly increasing)."""
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    j = bisect_right(xs, x)
    t = (x - xs[j - 1]) / (xs[j] - xs[j - 1])
    return ys[j - 1] + t * (ys[j] - ys[j - 1])


def fill_from_open_circuit_v(battery: BatteryParams, pack_v: float) -> tuple[float, float]:
    """The profile's OCV curve read backwards: (the fill y1 / (omega B) at the open-circuit
    pack voltage ``pack_v``, d fill / d pack_v there in 1/V). The fill is clipped to the
    curve's ends (a voltage above its top is its top's fill). Only with a curve: the
    linear default is no statement about the vehicle's pack (ValueError without one)."""
    if not battery.ocv_soc:
        raise ValueError("the profile gives no open-circuit voltage curve")
    n = cell_count(battery)
    cell_v = pack_v / n
    xs, ys = battery.ocv_cell_v, battery.ocv_soc
    j = min(max(bisect_right(xs, cell_v), 1), len(xs) - 1)
    slope = (ys[j] - ys[j - 1]) / (xs[j] - xs[j - 1]) / n  # the segment the voltage is in
    return _interpolate(xs, ys, cell_v), slope


def terminal_voltage_v(
    battery: BatteryParams, state: KibamState, discharge_current_a: float = 0.0
) -> float:
    """Open-circuit voltage from the available well's fill, minus the I R_int sag."""
    ocv = open_circuit_voltage_v(battery, state.available_charge_as)
    return max(0.0, ocv - discharge_current_a * battery.internal_resistance_ohm)
